// vdb_nuoffset slice TOOLPATH.vdb -o LAYERS.cli --layer-thickness T [--svg DIR]
#include <filesystem>

#include "commands.h"
#include "layer_output.h"
#include "nuoffset/errors.h"
#include "nuoffset/io/read_vdb.h"
#include "nuoffset/io/write_vdb.h"

namespace cli {

namespace {
struct SliceFlags {
  std::string input, units;
  MachineFlags machine;
  LayerFlags layers;
};

int runSlice(const SliceFlags& f, const GlobalFlags& g) {
  using namespace nuoffset;
  f.layers.check({f.input});
  ThreadLimit threads(g.threads);
  const MachineProfile machine = f.machine.load();
  const ProgressFn progress = makeProgress(g);
  VdbLevelSet in = readVdbLevelSet(f.input, "toolpath");
  // The file's unit (its 'units' metadata, else --units, else the profile's) to profile units.
  Unit unit = f.units.empty() ? machine.unit : parseUnit(f.units);
  if (f.units.empty() && in.metadata.count("units")) unit = parseUnit(in.metadata["units"]);
  const double s = unitScale(unit, machine.unit);
  openvdb::FloatGrid::Ptr toolpath = s != 1 ? scaledCopy(*in.grid, s) : in.grid;
  openvdb::FloatGrid::Ptr part;
  if (!f.layers.svgDir.empty()) {
    try {
      VdbLevelSet p = readVdbLevelSet(f.input, "part");
      if (p.grid->getName() == "part") part = s != 1 ? scaledCopy(*p.grid, s) : p.grid;
    } catch (const BadInput&) {
      // no part grid in the file: SVGs without the target underneath
    }
  }
  const std::string label = in.metadata.count("source_mesh")
                                ? std::filesystem::path(in.metadata["source_mesh"]).stem().string()
                                : std::filesystem::path(f.input).stem().string();
  std::vector<Box3> bounds{activeWorldBounds(*toolpath)};
  if (part) bounds.push_back(activeWorldBounds(*part));
  f.layers.check({f.input}, {bounds.front()});
  LayerOutputs out(f.layers, f.layers.output, true, true, {{1, label}}, unit,
                   unitScale(machine.unit, unit), planBounds(bounds));
  const SliceStats stats = sliceToolpath(*toolpath, f.layers, 1, part.get(), progress, out.sink());
  if (stats.layers == 0) throw BadInput(f.input + ": no layer plane cuts the toolpath");
  out.finish();
  if (!g.quiet)
    std::fprintf(stderr, "wrote %s (%zu layers)\n", f.layers.output.c_str(), stats.layers);
  return 0;
}
}  // namespace

Runner addSlice(CLI::App& app, const GlobalFlags& global) {
  auto f = std::make_shared<SliceFlags>();
  CLI::App* sub = app.add_subcommand(
      "slice", "Cut a toolpath .vdb (from compensate --vdb) into laser layers (CLI, SVG)");
  sub->add_option("toolpath", f->input, ".vdb with a 'toolpath' level set")->required();
  f->layers.add(*sub, "-o,--output", true);
  f->machine.add(*sub);
  sub->add_option("--units", f->units, "Unit of the .vdb if it has no 'units' metadata")
      ->check(CLI::IsMember({"mm", "in"}));
  return [f, &global] { return runSlice(*f, global); };
}

}  // namespace cli
