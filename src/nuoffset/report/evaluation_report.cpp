#include "nuoffset/report/evaluation_report.h"

#include <nlohmann/json.hpp>

#include "nuoffset/atomic_file.h"
#include "nuoffset/report/json_blocks.h"
#include "nuoffset/report/report.h"

namespace nuoffset {

namespace {
using nlohmann::json;

json stats(const WeightedStats& s) {
  return {{"samples", s.count},  {"area", s.area}, {"mean", s.mean}, {"rms", s.rms},
          {"max_abs", s.maxAbs}, {"min", s.min},   {"max", s.max}};
}

json grouped(const GroupedStats& g) {
  json groups = json::object(), dirs = json::object();
  for (const auto& [k, v] : g.groups) groups[k] = stats(v);
  for (const auto& [k, v] : g.directions) dirs[k] = stats(v);
  return {{"faces", stats(g.faces)},
          {"groups", groups},
          {"directions", dirs},
          {"edge_zone", stats(g.edgeZone)}};
}

/// Grouped figures over several outcomes (merged before finishing).
GroupedStats mergeAll(const std::vector<const GroupedStats*>& all) {
  GroupedStats out;
  for (const GroupedStats* g : all) {
    out.faces.merge(g->faces);
    out.edgeZone.merge(g->edgeZone);
    for (const auto& [k, v] : g->groups) out.groups[k].merge(v);
    for (const auto& [k, v] : g->directions) out.directions[k].merge(v);
  }
  out.faces.finish();
  out.edgeZone.finish();
  for (auto& [k, v] : out.groups) v.finish();
  for (auto& [k, v] : out.directions) v.finish();
  return out;
}

json outcome(const ModelOutcome& m) {
  json j = grouped(m.deviation);
  j["model"] = m.model;
  j["unresolved_samples"] = {{"faces", m.unresolved}, {"edge_zone", m.unresolvedEdgeZone}};
  j["toolpath_offset"] = grouped(m.offset);
  j["toolpath_volume"] = m.toolpathVolume;
  return j;
}

double directionMean(const GroupedStats& g, const char* d) {
  auto it = g.directions.find(d);
  return it == g.directions.end() ? std::nan("") : it->second.mean;
}

json orNull(double v) {
  return std::isnan(v) ? json(nullptr) : json(v);
}
}  // namespace

std::string toJson(const EvaluationReport& r) {
  json parts = json::array();
  std::vector<const GroupedStats*> uni, comp;
  for (const EvaluatedPart& p : r.parts) {
    const EvaluateResult& e = p.result;
    uni.push_back(&e.uniform.deviation);
    comp.push_back(&e.compensated.deviation);
    json timings = json::object();
    for (const auto& t : e.timings) timings[t.stage] = t.seconds;
    json part =
        detail::placementJson(p.meshUnit, p.rotateDegrees, p.placed, p.atX, p.atY, p.bounds);
    part.update(
        {{"input", p.input},
         {"volume", e.partVolume},
         {"samples", e.samples.size()},
         {"edge_zone_width", e.edgeZoneWidth},
         {"largest_uniform_error_here", p.platformUniformError},
         {"summary",
          {{"note",
            "offsets: how far the location-dependent toolpath lies inside the part (mean over "
            "the face); errors: largest |deviation| of the predicted part on faces"},
           {"bottom_offset", orNull(directionMean(e.compensated.offset, "-z"))},
           {"left_wall_offset", orNull(directionMean(e.compensated.offset, "-x"))},
           {"right_wall_offset", orNull(directionMean(e.compensated.offset, "+x"))},
           {"uniform_error", e.uniform.deviation.faces.maxAbs},
           {"compensated_error", e.compensated.deviation.faces.maxAbs}}},
         {"uniform", outcome(e.uniform)},
         {"compensated", outcome(e.compensated)},
         {"timings_seconds", timings}});
    parts.push_back(std::move(part));
  }
  json j = {
      {"tool", {{"name", "vdb_nuoffset"}, {"version", r.toolVersion}}},
      {"units", unitName(r.machine.unit)},
      {"sign",
       "deviation = predicted surface beyond the target along its outward normal (+ = part too "
       "big); the edge zone (within edge_zone_width of a convex edge, where the cure shape "
       "rounds the part physically) is left out of faces/groups/directions and reported as "
       "edge_zone"},
      {"machine", detail::machineJson(r.machine, r.model)},
      {"voxel_size", r.voxelSize},
      {"uniform", grouped(mergeAll(uni))},
      {"compensated", grouped(mergeAll(comp))},
      {"parts", parts},
      {"outputs",
       {{"png", r.png.empty() ? json(nullptr) : json(r.png)},
        {"vdb", r.vdb.empty() ? json(nullptr) : json(r.vdb)}}},
      {"total_seconds", r.totalSeconds},
      {"memory_bytes", {{"peak_rss", r.peakRssBytes}}}};
  return j.dump(2) + "\n";
}

void writeReport(const EvaluationReport& r, const std::string& path) {
  writeTextAtomically(path, toJson(r), "report");
}

}  // namespace nuoffset
