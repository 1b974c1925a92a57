// vdb_nuoffset evaluate PART [PART ...] --report R.json [--png MAP.png] [--vdb F]
#include <chrono>
#include <filesystem>

#include "commands.h"
#include "nuoffset/atomic_file.h"
#include "nuoffset/errors.h"
#include "nuoffset/io/write_png.h"
#include "nuoffset/io/write_vdb.h"
#include "nuoffset/memory.h"
#include "nuoffset/pipeline/evaluate.h"
#include "nuoffset/report/accuracy_map.h"
#include "nuoffset/report/evaluation_report.h"
#include "nuoffset/report/report.h"

namespace cli {

namespace {

struct EvaluateFlags {
  std::vector<std::string> inputs;
  std::string report, png, vdb;
  double edgeZone = 0;
  MachineFlags machine;
  PlacementFlags placement;  // per part
  ResolutionFlags resolution;
};

/// The per-part table on stderr: toolpath offsets of the bottom and the left and right
/// walls, and the largest face error with uniform and with location-dependent compensation.
void printSummary(const nuoffset::EvaluationReport& rep) {
  const std::string u = nuoffset::unitName(rep.machine.unit);
  std::fprintf(stderr, "\n%-3s %-22s %-16s %9s %9s %9s   %9s %9s\n", "#", "part", "at", "bottom",
               "left", "right", "err unif", "err comp");
  auto mean = [](const nuoffset::GroupedStats& g, const char* d) {
    auto it = g.directions.find(d);
    return it == g.directions.end() ? std::nan("") : it->second.mean;
  };
  for (size_t i = 0; i < rep.parts.size(); ++i) {
    const auto& p = rep.parts[i];
    const auto& off = p.result.compensated.offset;
    char at[40];
    std::snprintf(at, sizeof at, p.placed ? "(%.2f, %.2f)" : "as modelled", p.atX, p.atY);
    std::fprintf(stderr, "%-3zu %-22.22s %-16s %9.5f %9.5f %9.5f   %9.5f %9.5f\n", i + 1,
                 std::filesystem::path(p.input).filename().string().c_str(), at, mean(off, "-z"),
                 mean(off, "-x"), mean(off, "+x"), p.result.uniform.deviation.faces.maxAbs,
                 p.result.compensated.deviation.faces.maxAbs);
  }
  std::fprintf(stderr,
               "offsets: mean distance the compensated toolpath lies inside each face; errors: "
               "largest face deviation of the predicted part (edge zone excluded); all in %s\n\n",
               u.c_str());
}

int runEvaluate(const EvaluateFlags& f, const GlobalFlags& g) {
  using namespace nuoffset;
  const auto start = std::chrono::steady_clock::now();
  const size_t n = f.inputs.size();
  for (size_t i = 0; i < n; ++i) f.placement.placement(i, n);  // bad counts fail first
  for (const std::string* out : {&f.report, &f.png, &f.vdb})
    if (!out->empty()) checkOutputPath(*out, f.inputs);
  ThreadLimit threads(g.threads);
  const MachineProfile machine = f.machine.load();
  auto truth = makeCureShape(machine, false), uniform = makeCureShape(machine, true);
  const ProgressFn progress = makeProgress(g);

  // Read and place every part first: a bad file or placement fails before any work.
  std::vector<LoadedPart> loaded;
  for (size_t i = 0; i < n; ++i)
    loaded.push_back(
        loadPart(f.inputs[i], machine, f.placement, progress, true, truth.get(), i, n));

  EvaluateOptions o;
  f.resolution.apply(o.compensate, machine);
  o.compensate.memoryBudget = g.memoryBudgetBytes();
  o.compensate.progress = progress;
  o.edgeZone = f.edgeZone;
  o.keepDeviationGrids = !f.vdb.empty();

  EvaluationReport rep;
  rep.toolVersion = NUOFFSET_VERSION;
  rep.machine = machine;
  rep.model = truth->name();
  rep.png = f.png;
  rep.vdb = f.vdb;
  std::vector<openvdb::FloatGrid::ConstPtr> grids;
  for (size_t i = 0; i < n; ++i) {
    EvaluatedPart p;
    p.input = f.inputs[i];
    p.meshUnit = unitName(loaded[i].meshUnit);
    const Placement& placement = loaded[i].placement;
    p.rotateDegrees = placement.rotateDegrees;
    p.placed = placement.at.has_value();
    if (p.placed) p.atX = (*placement.at)[0], p.atY = (*placement.at)[1];
    p.bounds = loaded[i].mesh.bounds();
    p.result = evaluate(loaded[i].mesh, *truth, *uniform, o);
    const Vec3 c = p.bounds.center();
    p.platformUniformError = largestUniformError(*truth, *uniform, c.x, c.y);
    rep.voxelSize = p.result.voxelSize;
    if (!f.vdb.empty()) {
      const std::string suffix = n > 1 ? "_" + std::to_string(i + 1) : "";
      for (ModelOutcome* m : {&p.result.uniform, &p.result.compensated}) {
        const bool comp = m == &p.result.compensated;
        m->deviationGrid->setName((comp ? "deviation" : "deviation_uniform") + suffix);
        m->deviationGrid->insertMeta(
            "description",
            openvdb::StringMetadata(std::string("phi_target - phi_predicted on the target's "
                                                "band, length units (+ = predicted part too "
                                                "big), ") +
                                    (comp ? "location-dependent" : "uniform") + " compensation"));
        grids.push_back(m->deviationGrid);
      }
    }
    rep.parts.push_back(std::move(p));
  }
  if (!g.quiet) printSummary(rep);

  if (!f.png.empty()) {
    std::vector<AccuracyMapPart> panels;
    for (const EvaluatedPart& p : rep.parts)
      panels.push_back({std::filesystem::path(p.input).filename().string(), &p.result, p.bounds});
    AccuracyMapSetting st;
    st.unit = unitName(machine.unit);
    st.platformX = machine.platformX;
    st.platformY = machine.platformY;
    writePng(f.png, renderAccuracyMap(panels, *truth, *uniform, st),
             {{"Title", "vdb_nuoffset accuracy map"},
              {"Software", "vdb_nuoffset " NUOFFSET_VERSION},
              {"Description", "deviation of the predicted part from the target (" + st.unit +
                                  "), uniform vs location-dependent compensation, machine " +
                                  machine.name}});
  }
  if (!f.vdb.empty()) {
    // Deviation grids are in profile units; write them in the first part's mesh unit.
    const Unit unit = loaded.front().meshUnit;
    writeVdb(f.vdb, grids, vdbMetadata(machine, *truth, unit, rep.voxelSize, f.inputs.front()),
             unitScale(machine.unit, unit));
  }
  rep.peakRssBytes = peakRssBytes();
  rep.totalSeconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  writeReport(rep, f.report);
  if (!g.quiet) std::fprintf(stderr, "wrote %s\n", f.report.c_str());
  return 0;
}

}  // namespace

Runner addEvaluate(CLI::App& app, const GlobalFlags& global) {
  auto f = std::make_shared<EvaluateFlags>();
  CLI::App* sub = app.add_subcommand(
      "evaluate",
      "Compensate parts uniformly and location-dependently, simulate both with the true cure "
      "shape, and report the deviation from the target (JSON, PNG, .vdb)");
  sub->add_option("parts", f->inputs, "Part meshes (.stl, .obj, .ply, .off), closed")->required();
  sub->add_option("--report", f->report, "JSON report to write")->required();
  sub->add_option("--png", f->png, "Accuracy picture to write (PNG)");
  sub->add_option("--vdb", f->vdb, "Also write 'deviation' grids on the target's band (.vdb)");
  f->machine.add(*sub);
  f->placement.add(*sub, /*perPart=*/true);
  f->resolution.add(*sub);
  sub->add_option("--edge-zone", f->edgeZone,
                  "Width around convex edges left out of the face figures (profile unit; "
                  "default: the cure shape's extent + 2 voxels)");
  return [f, &global] { return runEvaluate(*f, global); };
}

}  // namespace cli
