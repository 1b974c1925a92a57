// vdb_nuoffset compensate PART -o TOOLPATH.stl [--vdb F] [--report R.json] ...
#include <cmath>
#include <filesystem>

#include "commands.h"
#include "layer_output.h"
#include "nuoffset/atomic_file.h"
#include "nuoffset/pipeline/compensate.h"
#include "part_run.h"

namespace cli {

namespace {

struct CompensateFlags {
  std::string input, output, vdb, report;
  MachineFlags machine;
  LayerFlags layers;
  PlacementFlags placement;
  ResolutionFlags resolution;
  double adaptivity = std::nan("");    ///< NaN: not given
  double maxDeviation = std::nan("");  ///< NaN: not given (a tenth of a voxel)
  double tileSize = 0;                 ///< 0: tiles only when the part does not fit the budget
  bool sharpFeatures = true;
  bool noSimplify = false;
  bool uniform = false;
  bool skipSelfIntersections = false;
};

int runCompensate(const CompensateFlags& f, const GlobalFlags& g) {
  using namespace nuoffset;
  PartRun run;
  run.input = f.input;
  run.stl = f.output;
  run.vdb = f.vdb;
  run.layers = &f.layers;
  run.report = !f.report.empty();
  run.checkSelfIntersections = !f.skipSelfIntersections;
  run.voxelFlag = f.resolution.voxel;
  run.tolerance = f.resolution.tolerance;
  // Check every output before any work, so a bad path fails fast and writes nothing.
  for (const std::string* out : {&f.output, &f.vdb, &f.report})
    if (!out->empty()) checkOutputPath(*out, {f.input});
  f.layers.check({f.input});
  ThreadLimit threads(g.threads);
  const MachineProfile machine = f.machine.load();
  auto shape = makeCureShape(machine, f.uniform);
  const ProgressFn progress = makeProgress(g);
  const LoadedPart loaded =
      loadPart(f.input, machine, f.placement, progress, !f.skipSelfIntersections, shape.get());
  f.layers.check({f.input}, {loaded.mesh.bounds()});
  std::unique_ptr<LayerOutputs> layers;
  if (f.layers.wanted()) {
    layers =
        std::make_unique<LayerOutputs>(f.layers, f.layers.output, true, true,
                                       std::vector<std::pair<int, std::string>>{
                                           {1, std::filesystem::path(f.input).stem().string()}},
                                       loaded.meshUnit, unitScale(machine.unit, loaded.meshUnit),
                                       planBounds({loaded.mesh.bounds()}));
    run.layerSink = &layers->sink();
    run.layerFile = f.layers.output;
    run.layerReference = !f.layers.svgDir.empty();
  }

  CompensateOptions o;
  f.resolution.apply(o, machine);
  if (!std::isnan(f.adaptivity))
    o.adaptivity = f.adaptivity;
  else if (!std::isnan(f.maxDeviation))
    o.maxDeviation = f.maxDeviation;
  else
    o.maxDeviation =
        kDefaultMaxDeviationVoxels * resolvedVoxelSize(o, *shape, loaded.mesh.bounds());
  o.sharpFeatures = f.sharpFeatures;
  o.simplify = !f.noSimplify;
  o.untangle = !f.skipSelfIntersections;
  o.measureDeviation = !f.report.empty();
  o.keepGrids = !f.vdb.empty();
  o.keepToolpathField = f.layers.wanted();
  o.memoryBudget = g.memoryBudgetBytes();
  o.tileSize = f.tileSize;
  o.tileWhenNeeded = true;
  o.progress = progress;
  auto writeReport = [&](const nlohmann::json& report) {
    if (!f.report.empty() && !report.is_null())
      writeTextAtomically(f.report, report.dump(2) + "\n", "report");
  };
  PartOutcome out;
  try {
    out = compensateAndWrite(loaded, machine, *shape, o, run, progress);
  } catch (const PartRefused& e) {
    writeReport(e.report);  // the toolpath is not written; the report says why
    throw;
  }
  if (layers) layers->finish();
  writeReport(out.report);
  if (!g.quiet) {
    const CompensateResult& r = out.result;
    std::fprintf(stderr, "wrote %s (%zu triangles, voxel %g %s, %zu active voxels",
                 f.output.c_str(), out.toolpathTriangles, r.voxelSize,
                 unitName(machine.unit).c_str(), r.partActiveVoxels);
    if (r.tiles) std::fprintf(stderr, ", %zu tiles of %d voxels", r.tiles, r.tileVoxels);
    std::fprintf(stderr, ")\n");
  }
  return 0;
}

}  // namespace

Runner addCompensate(CLI::App& app, const GlobalFlags& global) {
  auto flags = std::make_shared<CompensateFlags>();
  CLI::App* sub = app.add_subcommand(
      "compensate", "Compute the location-dependent laser toolpath of a part (STL, .vdb, report)");
  sub->add_option("part", flags->input, "Part mesh (.stl, .obj, .ply, .off), closed")->required();
  sub->add_option("-o,--output", flags->output,
                  "Toolpath mesh to write: binary STL, or 3MF (.3mf: with its unit and metadata)")
      ->required();
  sub->add_option("--vdb", flags->vdb, "Also write part, toolpath and compensation grids (.vdb)");
  sub->add_option("--report", flags->report, "Also write a JSON report");
  flags->machine.add(*sub);
  flags->placement.add(*sub);
  flags->resolution.add(*sub);
  CLI::Option* bound =
      sub->add_option("--max-deviation", flags->maxDeviation,
                      "Bound on the toolpath mesh's distance from its level set's zero set "
                      "(profile unit; default a tenth of a voxel): the mesh is adaptive and "
                      "simplified only within it")
          ->check(kPositive);
  CLI::Option* adaptivity =
      sub->add_option("--adaptivity", flags->adaptivity,
                      "Expert override: OpenVDB mesh adaptivity in [0, 1], used as it is instead "
                      "of --max-deviation, with no bound (0: one vertex per surface voxel)")
          ->check(CLI::Range(0.0, 1.0))
          ->excludes(bound);
  sub->add_flag("--no-mesh-simplify", flags->noSimplify,
                "Expert: write the bounded mesher's mesh as it is, without the error-bounded "
                "simplification within the bound")
      ->excludes(adaptivity);
  sub->add_flag("--sharp-features,!--no-sharp-features", flags->sharpFeatures,
                "Put vertices on the toolpath's sharp edges and corners (quadratic-error "
                "points of the erosion's Hermite normals; the default). --no-sharp-features: "
                "place them at the mean of the cell's crossings, which bevels the edges");
  sub->add_option("--tile-size", flags->tileSize,
                  "Compute the toolpath in square tiles of this side (profile unit), one at a "
                  "time; without it a part tiles itself only when it does not fit "
                  "--memory-budget")
      ->check(kPositive);
  sub->add_flag("--uniform", flags->uniform,
                "Use the platform-centre shape everywhere (today's practice), for comparison");
  sub->add_flag(
      "--no-self-intersection-check", flags->skipSelfIntersections,
      "Neither look for self-intersecting triangles in the input and the toolpath nor "
      "refuse a toolpath that has them, and do not untangle it (faster on large "
      "meshes; sharp features and the bound, both on by default, still untangle what they "
      "move)");
  flags->layers.add(*sub, "--layers");
  return [flags, &global] { return runCompensate(*flags, global); };
}

}  // namespace cli
