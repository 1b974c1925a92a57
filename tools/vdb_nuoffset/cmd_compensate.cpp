// vdb_nuoffset compensate PART -o TOOLPATH.stl [--vdb F] [--report R.json] ...
#include <chrono>
#include <filesystem>

#include "commands.h"
#include "layer_output.h"
#include "nuoffset/errors.h"
#include "nuoffset/io/atomic_file.h"
#include "nuoffset/io/write_vdb.h"
#include "nuoffset/mesh/write_stl.h"
#include "nuoffset/pipeline/compensate.h"
#include "nuoffset/report/report.h"
#include "nuoffset/volume/slice.h"
#include "part_report.h"

namespace cli {

namespace {

struct CompensateFlags {
  std::string input, output, vdb, report;
  MachineFlags machine;
  LayerFlags layers;
  PlacementFlags placement;
  double voxel = 0, tolerance = 0, adaptivity = 0;
  bool uniform = false;
  bool skipSelfIntersections = false;
};

int runCompensate(const CompensateFlags& f, const GlobalFlags& g) {
  using namespace nuoffset;
  const auto start = std::chrono::steady_clock::now();
  // Check every output before any work, so a bad path fails fast and writes nothing.
  for (const std::string* out : {&f.output, &f.vdb, &f.report})
    if (!out->empty()) checkOutputPath(*out, {f.input});
  f.layers.check({f.input});
  ThreadLimit threads(g.threads);
  const MachineProfile machine = f.machine.load();
  auto shape = makeCureShape(machine, f.uniform);
  const ProgressFn progress = makeProgress(g.quiet);
  LoadedPart loaded =
      loadPart(f.input, machine, f.placement, progress, !f.skipSelfIntersections, shape.get());
  const TriangleMesh& part = loaded.mesh;
  const Unit meshUnit = loaded.meshUnit;

  CompensateOptions o;
  o.voxelSize = f.voxel;
  o.tolerance = f.tolerance;
  if (o.voxelSize <= 0 && o.tolerance <= 0) o.voxelSize = defaultVoxelSize(machine);
  o.adaptivity = f.adaptivity;
  o.keepGrids = !f.vdb.empty();
  o.keepToolpathField = f.layers.wanted();
  o.memoryBudget = g.memoryBudgetBytes();
  o.progress = progress;
  CompensateResult r = compensate(part, *shape, o);
  if (r.toolpath.triangles.empty())
    throw BadInput(f.input +
                   ": nothing is left to draw: the part is thinner than the cure shape "
                   "everywhere (beam radius " +
                   std::to_string(machine.beamRadius) + ", cure depth " +
                   std::to_string(machine.cureDepth) + " " + unitName(machine.unit) + ")");

  const double back = unitScale(machine.unit, meshUnit);
  writeStl(r.toolpath, f.output, back,
           "vdb_nuoffset " NUOFFSET_VERSION " toolpath, unit " + unitName(meshUnit));
  if (!f.vdb.empty())
    writeCompensationVdb(f.vdb, r, vdbMetadata(machine, *shape, meshUnit, r.voxelSize, f.input),
                         back);
  size_t layerCount = 0;
  if (f.layers.wanted()) {
    std::vector<Layer> layers = sliceToolpath(*r.toolpathField, f.layers, 1, progress);
    std::vector<Layer> targets;
    if (!f.layers.svgDir.empty())
      for (const Layer& L : layers) targets.push_back({L.z, sliceLevelSet(*r.part, L.z)});
    layerCount = layers.size();
    writeLayerOutputs(f.layers, std::move(layers), std::move(targets),
                      {{1, std::filesystem::path(f.input).stem().string()}}, machine, meshUnit);
  }
  if (!f.report.empty()) {
    PartOutputs out;
    out.input = f.input;
    out.output = f.output;
    out.layers = f.layers.output;
    out.layerCount = layerCount;
    out.layerThickness = f.layers.thickness;
    out.voxelFlag = f.voxel;
    out.tolerance = f.tolerance;
    out.adaptivity = f.adaptivity;
    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const CompensationReport rep =
        partReport(loaded, f.placement.placement(), machine, *shape, r, out);
    writeReport(rep, f.report);
  }
  if (!g.quiet) {
    std::fprintf(stderr, "wrote %s (%zu triangles, voxel %g %s, %zu active voxels)\n",
                 f.output.c_str(), r.toolpath.triangles.size(), r.voxelSize,
                 unitName(machine.unit).c_str(), r.partActiveVoxels);
  }
  return 0;
}

}  // namespace

Runner addCompensate(CLI::App& app, const GlobalFlags& global) {
  auto flags = std::make_shared<CompensateFlags>();
  CLI::App* sub = app.add_subcommand(
      "compensate", "Compute the location-dependent laser toolpath of a part (STL, .vdb, report)");
  sub->add_option("part", flags->input, "Part mesh (.stl, .obj, .ply, .off), closed")->required();
  sub->add_option("-o,--output", flags->output, "Toolpath STL to write (binary)")->required();
  sub->add_option("--vdb", flags->vdb, "Also write part, toolpath and compensation grids (.vdb)");
  sub->add_option("--report", flags->report, "Also write a JSON report");
  flags->machine.add(*sub);
  flags->placement.add(*sub);
  auto* voxel = sub->add_option("--voxel", flags->voxel,
                                "Voxel size (profile unit; default beam radius / 2.5)");
  sub->add_option("--tolerance", flags->tolerance,
                  "Pick the voxel for this accuracy (profile unit): voxel = min(EPS, min(a, c)/2)")
      ->excludes(voxel);
  sub->add_option("--adaptivity", flags->adaptivity, "Mesh adaptivity in [0, 1] (default 0)")
      ->check(CLI::Range(0.0, 1.0));
  sub->add_flag("--uniform", flags->uniform,
                "Use the platform-centre shape everywhere (today's practice), for comparison");
  sub->add_flag("--no-self-intersection-check", flags->skipSelfIntersections,
                "Skip counting self-intersections (faster on large meshes)");
  flags->layers.add(*sub, "--layers");
  return [flags, &global] { return runCompensate(*flags, global); };
}

}  // namespace cli
