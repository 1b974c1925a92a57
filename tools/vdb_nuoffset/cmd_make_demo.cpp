// vdb_nuoffset make-demo DIR: write the project's own demo parts (inches).
#include <filesystem>

#include "commands.h"
#include "nuoffset/errors.h"
#include "nuoffset/mesh/primitives.h"
#include "nuoffset/mesh/write_stl.h"

namespace cli {

Runner addMakeDemo(CLI::App& app, const GlobalFlags& global) {
  auto dir = std::make_shared<std::string>();
  CLI::App* sub = app.add_subcommand("make-demo", "Write the bundled demo parts (inch STL) to DIR");
  sub->add_option("dir", *dir, "Output folder")->required();
  auto plate = std::make_shared<bool>(false);
  sub->add_flag("--bench-plate", *plate,
                "Also write plate_24x20in_40holes.stl, the large-platform bench part");
  return [dir, plate, &global] {
    using namespace nuoffset;
    if (!std::filesystem::is_directory(*dir)) throw BadInput(*dir + ": not a folder");
    const auto path = [&](const char* n) { return (std::filesystem::path(*dir) / n).string(); };
    writeStl(makeFrame({0, 0, 0.2}, {1.0, 0.8, 0.4}, 0.4), path("frame.stl"), 1.0,
             "vdb_nuoffset demo: frame 1 x 0.8 x 0.4 in, 0.4 in hole");
    writeStl(makeBox({0, 0, 0.5}, {1, 1, 1}), path("cube_1in.stl"), 1.0,
             "vdb_nuoffset demo: 1 in cube");
    writeStl(makeBox({0, 0, 0.5}, {4, 4, 1}), path("cube_4x4x1in.stl"), 1.0,
             "vdb_nuoffset demo: 4 x 4 x 1 in block (the seed paper's corner part)");
    // The large-platform bench part: 8 x 5 cells of 3 x 4 in, a 1 in hole in each.
    if (*plate)
      writeStl(makePlateWithHoles({0, 0, 0.25}, {24, 20, 0.5}, 8, 5, 0.5, 16),
               path("plate_24x20in_40holes.stl"), 1.0,
               "vdb_nuoffset demo: plate 24 x 20 x 0.5 in, 40 holes of 1 in");
    if (!global.quiet)
      std::fprintf(stderr, "wrote frame.stl, cube_1in.stl, cube_4x4x1in.stl%s in %s\n",
                   *plate ? " and plate_24x20in_40holes.stl" : "", dir->c_str());
    return 0;
  };
}

}  // namespace cli
