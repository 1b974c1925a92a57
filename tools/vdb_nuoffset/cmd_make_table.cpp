// vdb_nuoffset make-table -o TABLE.csv [--spacing S] [--profiles] [machine flags]: sample a
// cure model on a grid over the platform and write it as a calibration table or as sampled
// profiles (the formats measured shapes use).
#include "commands.h"
#include "nuoffset/atomic_file.h"
#include "nuoffset/shape/calibration_table.h"
#include "nuoffset/shape/sampled_profiles.h"

namespace cli {

namespace {
struct MakeTableFlags {
  std::string output;
  double spacing = 1;
  bool profiles = false;
  int rings = 6, perRing = 24;
  MachineFlags machine;
};
}  // namespace

Runner addMakeTable(CLI::App& app, const GlobalFlags& global) {
  auto f = std::make_shared<MakeTableFlags>();
  CLI::App* sub = app.add_subcommand(
      "make-table",
      "Sample the machine's cure model on a grid over the platform as a calibration table (CSV)");
  sub->add_option("-o,--output", f->output, "Table to write (.csv)")->required();
  sub->add_option("--spacing", f->spacing, "Node spacing (profile unit; default 1)")
      ->check(kPositive);
  sub->add_flag("--profiles", f->profiles,
                "Write sampled cure profiles (x,y,px,py,pz boundary points) instead of a table");
  sub->add_option("--rings", f->rings, "With --profiles: latitude rings per node (default 6)")
      ->check(kPositive);
  sub->add_option("--per-ring", f->perRing,
                  "With --profiles: points per ring and on the rim (default 24)")
      ->check(CLI::Range(3, 10000));
  f->machine.add(*sub);
  return [f, &global] {
    using namespace nuoffset;
    checkOutputPath(f->output);
    const MachineProfile machine = f->machine.load();
    const auto model = makeCureShape(machine, false);
    if (f->profiles)
      writeTextAtomically(
          f->output,
          formatSampledProfiles(*model, machine.platformSize(), f->spacing, f->rings, f->perRing),
          "sampled profiles");
    else
      writeTextAtomically(f->output,
                          formatCalibrationTable(*model, machine.platformSize(), f->spacing),
                          "calibration table");
    if (!global.quiet)
      std::fprintf(stderr, "wrote %s: the %s model of '%s' every %g %s\n", f->output.c_str(),
                   model->name().c_str(), machine.name.c_str(), f->spacing,
                   unitName(machine.unit).c_str());
    return 0;
  };
}

}  // namespace cli
