// vdb_nuoffset simulate TOOLPATH -o PREDICTED.stl [--layered T] [--vdb F]
#include <filesystem>

#include "commands.h"
#include "nuoffset/atomic_file.h"
#include "nuoffset/errors.h"
#include "nuoffset/io/read_vdb.h"
#include "nuoffset/io/write_vdb.h"
#include "nuoffset/mesh/read_mesh.h"
#include "nuoffset/mesh/validate_mesh.h"
#include "nuoffset/mesh/write_stl.h"
#include "nuoffset/pipeline/simulate.h"
#include "nuoffset/volume/extract.h"

namespace cli {

namespace {

struct SimulateFlags {
  std::string input, output, vdb;
  MachineFlags machine;
  std::string units;
  double voxel = 0, layered = 0, firstLayer = 0;
  /// Sharp features: asked for, or refused; neither: on for the continuous dilation, off for
  /// the layered one (no Hermite normals).
  bool sharpFeatures = false, noSharpFeatures = false;
};

bool isVdb(const std::string& path) {
  return std::filesystem::path(path).extension() == ".vdb";
}

int runSimulate(const SimulateFlags& f, const GlobalFlags& g) {
  using namespace nuoffset;
  for (const std::string* out : {&f.output, &f.vdb})
    if (!out->empty()) checkOutputPath(*out, {f.input});
  ThreadLimit threads(g.threads);
  const MachineProfile machine = f.machine.load();
  auto shape = makeCureShape(machine, false);
  const ProgressFn progress = makeProgress(g);
  if (f.layered < 0 || f.voxel < 0) throw BadInput("--layered and --voxel must be positive");
  if (f.sharpFeatures && f.layered > 0)
    throw BadInput(
        "--sharp-features: the layered prediction has no Hermite normals; use it "
        "with the continuous dilation");

  // The toolpath is already in platform coordinates: convert units, check the platform.
  Unit unit = f.units.empty() ? machine.unit : parseUnit(f.units);
  TriangleMesh toolpath;
  double voxel = f.voxel;
  if (isVdb(f.input)) {
    VdbLevelSet in = readVdbLevelSet(f.input, "toolpath");
    if (f.units.empty() && in.metadata.count("units")) unit = parseUnit(in.metadata["units"]);
    const double s = unitScale(unit, machine.unit);
    openvdb::FloatGrid::Ptr grid = s != 1 ? scaledCopy(*in.grid, s) : in.grid;
    if (voxel <= 0) voxel = grid->voxelSize()[0];
    toolpath = extractSurface(*grid);
    if (toolpath.triangles.empty()) throw BadInput(f.input + ": the toolpath grid has no surface");
  } else {
    toolpath = readMesh(f.input);
    const MeshValidation v = validateMesh(toolpath, f.input);
    for (const auto& w : v.warnings) warn(f.input + ": " + w);
    toolpath = placeOnPlatform(std::move(toolpath), unit, {}, machine, f.input);
  }
  if (voxel <= 0) voxel = defaultVoxelSize(machine);

  SimulateOptions o;
  o.voxelSize = voxel;
  o.layerThickness = f.layered;
  o.firstLayer = f.firstLayer;
  o.sharpFeatures = f.sharpFeatures || (!f.noSharpFeatures && !(f.layered > 0));
  o.memoryBudget = g.memoryBudgetBytes();
  o.progress = progress;
  const double back = unitScale(machine.unit, unit);
  o.writtenScale = back;
  SimulateResult r = simulate(toolpath, *shape, o);

  writeValidStl(r.predicted, f.output, back,
                "vdb_nuoffset " NUOFFSET_VERSION " predicted part, unit " + unitName(unit),
                kSheetSeparationVoxels * voxel * back);
  if (!f.vdb.empty()) {
    auto meta = vdbMetadata(machine, *shape, unit, voxel, f.input);
    meta["simulation"] = f.layered > 0 ? "layered, layer " + std::to_string(f.layered * back)
                                       : std::string("continuous");
    r.predictedGrid->insertMeta(
        "description",
        openvdb::StringMetadata("level set of the predicted part P = union of E_v over the "
                                "toolpath (negative inside; zero set exact, not a distance "
                                "field away from faces)"));
    writeVdb(f.vdb, {r.predictedGrid, r.toolpathGrid}, meta, back);
  }
  if (!g.quiet)
    std::fprintf(stderr, "wrote %s (%zu triangles, %s, voxel %g %s)\n", f.output.c_str(),
                 r.predicted.triangles.size(), f.layered > 0 ? "layered" : "continuous", voxel,
                 unitName(machine.unit).c_str());
  return 0;
}

}  // namespace

Runner addSimulate(CLI::App& app, const GlobalFlags& global) {
  auto flags = std::make_shared<SimulateFlags>();
  CLI::App* sub = app.add_subcommand(
      "simulate", "Predict the part a toolpath cures with the true cure shape (STL, .vdb)");
  sub->add_option("toolpath", flags->input,
                  "Toolpath: a mesh (.stl, .obj, .ply, .off) in platform coordinates, or a .vdb "
                  "with a 'toolpath' level set")
      ->required();
  sub->add_option("-o,--output", flags->output, "Predicted part STL to write")->required();
  sub->add_option("--vdb", flags->vdb, "Also write the 'predicted' and 'toolpath' grids (.vdb)");
  flags->machine.add(*sub);
  sub->add_option("--units", flags->units,
                  "Unit of the toolpath file (default: the .vdb's 'units', else the profile's)")
      ->check(CLI::IsMember({"mm", "in"}));
  sub->add_option("--voxel", flags->voxel,
                  "Voxel size (profile unit; default the .vdb's, else beam radius / 2.5)");
  sub->add_option("--layered", flags->layered,
                  "Draw only the planes z = k T (profile unit): what the machine does; shows "
                  "the layer steps. Default: the continuous dilation");
  sub->add_option("--first-layer", flags->firstLayer,
                  "With --layered: height of the plane k = 0 (profile unit, default 0)");
  CLI::Option* sharp =
      sub->add_flag("--sharp-features", flags->sharpFeatures,
                    "Put the predicted part's vertices on its sharp edges and corners (the "
                    "dilation's Hermite normals; continuous dilation only, where it is the "
                    "default)");
  sub->add_flag("--no-sharp-features", flags->noSharpFeatures,
                "Place the predicted part's vertices at the mean of each cell's crossings")
      ->excludes(sharp);
  return [flags, &global] { return runSimulate(*flags, global); };
}

}  // namespace cli
