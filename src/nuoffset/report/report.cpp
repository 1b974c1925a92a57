#include "nuoffset/report/report.h"

#include <fstream>
#include <nlohmann/json.hpp>

#include "nuoffset/atomic_file.h"
#include "nuoffset/errors.h"
#include "nuoffset/report/json_blocks.h"

namespace nuoffset {

namespace {
/// The toolpath mesh's measured distance from its level set's zero set (world and voxels).
nlohmann::json deviationJson(const MeshDeviation& d, double voxel) {
  return {{"max", d.max},
          {"rms", d.rms},
          {"max_voxels", d.max / voxel},
          {"rms_voxels", d.rms / voxel},
          {"samples", d.samples},
          {"sharp_features",
           {{"note",
             "samples in sharp-feature cells, measured against the erosion's Hermite "
             "planes, and in cells within a voxel of one (trilinear): bounded by the "
             "sharp-feature placement, not by max_deviation"},
            {"max", d.featureMax},
            {"max_voxels", d.featureMax / voxel},
            {"samples", d.featureSamples}}}};
}

/// The bounded mesh's simplification (null when it did not run).
nlohmann::json simplificationJson(const SimplifyReport& s) {
  if (!s.trianglesBefore) return nullptr;
  return {{"triangles_before", s.trianglesBefore},
          {"vertices_removed", s.verticesRemoved},
          {"attempts", s.attempts},
          {"kept", s.kept}};
}

/// The mesh stage's phases (ExtractStats::phases), in seconds, summed over tiles.
nlohmann::json phasesJson(const std::vector<StageTiming>& phases) {
  nlohmann::json j = nlohmann::json::object();
  for (const StageTiming& p : phases) j[p.stage] = p.seconds;
  return j;
}

nlohmann::json defects(const MeshDefects& d) {
  using nlohmann::json;
  return {{"boundary_edges", d.boundaryEdges},
          {"non_manifold_edges", d.nonManifoldEdges},
          {"misoriented_edges", d.misorientedEdges},
          {"non_manifold_vertices", d.nonManifoldVertices},
          {"zero_area_triangles", d.zeroAreaTriangles},
          {"self_intersections",
           d.selfIntersectionsCounted ? json(d.selfIntersections) : json(nullptr)}};
}

nlohmann::json range(const WeightedStats& s) {
  return {
      {"triangles", s.count}, {"area", s.area}, {"min", s.min}, {"mean", s.mean}, {"max", s.max}};
}
}  // namespace

nlohmann::json layersJson(const LayerReport& r) {
  using nlohmann::json;
  if (r.file.empty()) return nullptr;
  json hatch = nullptr;
  if (r.hatch)
    hatch = {
        {"spacing", r.hatch->spacing},
        {"angle_degrees", r.hatch->angleDegrees},
        {"rotation_degrees", r.hatch->rotationDegrees},
        {"borders", r.hatch->borders},
        {"border_spacing", r.hatch->borders > 0 ? json(r.hatch->borderStep()) : json(nullptr)}};
  return {{"file", r.file},
          {"format", r.format},
          {"count", r.stats.layers},
          {"thickness", r.thickness},
          {"contours", r.stats.contours},
          {"hatch", hatch},
          {"hatches", r.stats.hatches},
          {"marked_length", r.stats.lengths.marked},
          {"jump_length", r.stats.lengths.jump},
          {"max_layers_held", r.stats.maxLayersHeld}};
}

nlohmann::json reportJson(const CompensationReport& r) {
  using nlohmann::json;
  const std::string u = unitName(r.machine.unit);
  json timings = json::object();
  for (const auto& t : r.timings) timings[t.stage] = t.seconds;
  json warnings = r.validation.warnings;
  json j = {
      {"tool", {{"name", "vdb_nuoffset"}, {"version", r.toolVersion}}},
      {"units", u},
      {"input",
       {{"file", r.input},
        {"volume", r.partVolume},
        {"validation",
         {{"misoriented_edges", r.validation.topology.misorientedEdges},
          {"degenerate_triangles", r.validation.degenerateTriangles},
          {"self_intersections", r.validation.selfIntersections},
          {"inside_out", r.validation.insideOut},
          {"shells", r.validation.topology.components},
          {"warnings", warnings}}}}},
      {"machine", detail::machineJson(r.machine, r.model)},
      {"resolution",
       {{"voxel_size", r.voxelSize},
        {"tolerance", r.tolerance > 0 ? json(r.tolerance) : json(nullptr)},
        {"adaptivity", r.adaptivity},
        {"max_deviation", r.maxDeviation > 0 ? json(r.maxDeviation) : json(nullptr)},
        {"part_band_voxels",
         {{"exterior", r.partBand.exterior}, {"interior", r.partBand.interior}}},
        {"tiles", r.tiles ? json{{"count", r.tiles},
                                 {"side_voxels", r.tileVoxels},
                                 {"halo_voxels", r.tileHaloVoxels}}
                          : json(nullptr)}}},
      {"voxels",
       {{"part_active", r.partActiveVoxels},
        {"toolpath_active", r.toolpathActiveVoxels},
        {"erode",
         {{"visited", r.erode.voxels},
          {"exact", r.erode.exact},
          {"clamped_outside", r.erode.clampedOutside},
          {"clamped_inside", r.erode.clampedInside},
          {"samples", r.erode.samples},
          {"direction_searches", r.erode.lineSearches},
          {"leaves", r.erode.leaves},
          {"kink_free_leaves", r.erode.smoothLeaves}}}}},
      {"timings_seconds", timings},
      {"total_seconds", r.totalSeconds},
      {"memory_bytes", {{"peak_rss", r.peakRssBytes}, {"estimated_peak", r.estimatedPeakBytes}}},
      {"beam_angle_degrees", {{"min", r.beamAngle.minDegrees}, {"max", r.beamAngle.maxDegrees}}},
      {"offset_distance",
       {{"note",
         "distance from the toolpath surface to the part surface, at toolpath triangle "
         "centroids, by toolpath normal: up n_z > 0.5, down n_z < -0.5, walls otherwise"},
        {"up_facing", range(r.offsets.upFacing)},
        {"down_facing", range(r.offsets.downFacing)},
        {"walls", range(r.offsets.walls)}}},
      {"output",
       {{"file", r.output},
        {"written", r.refusal.empty()},
        {"refused", r.refusal.empty() ? json(nullptr) : json(r.refusal)},
        {"triangles", r.toolpathTriangles},
        {"volume", r.toolpathVolume},
        {"deviation", r.deviation ? deviationJson(*r.deviation, r.voxelSize) : json(nullptr)},
        {"mesh",
         {{"meshings", r.mesh.meshings},
          {"sharp_vertices", r.mesh.sharpVertices},
          {"sharp_vertices_undone", r.mesh.untangledVertices},
          {"vertices_unprojected", r.mesh.unprojectedVertices},
          {"triangles_checked_for_crossings", r.mesh.foldTriangles},
          {"crossing_pairs_found", r.mesh.crossingPairsFound},
          {"crossing_pairs_left", r.mesh.crossingPairsLeft},
          {"crossing_triangles_as_written", r.mesh.crossingTriangles},
          {"quads_flipped", r.mesh.flippedQuads},
          {"simplification", simplificationJson(r.mesh.simplification)},
          {"cells_kept_unmerged", r.mesh.refinedCells},
          {"edges_split_to_the_bound", r.mesh.splitEdges},
          {"phases_seconds", phasesJson(r.mesh.phases)}}},
        {"mesh_defects",
         {{"before_repair", defects(r.meshRepair.before)},
          {"written", defects(r.meshRepair.after)},
          {"repairs",
           {{"zero_area_triangles_removed", r.meshRepair.removedTriangles},
            {"neighbours_split", r.meshRepair.splitTriangles},
            {"coincident_vertices_merged", r.meshRepair.mergedVertices},
            {"short_edges_collapsed", r.meshRepair.collapsedEdges},
            {"vertex_copies_for_sheets", r.meshRepair.splitVertices}}}}}}},
      {"layers", layersJson(r.layers)},
  };
  j["input"].update(
      detail::placementJson(r.meshUnit, r.rotateDegrees, r.placed, r.atX, r.atY, r.partBounds));
  return j;
}

std::string toJson(const CompensationReport& r) {
  return reportJson(r).dump(2) + "\n";
}

void writeReport(const CompensationReport& r, const std::string& path) {
  writeTextAtomically(path, toJson(r), "report");
}

}  // namespace nuoffset
