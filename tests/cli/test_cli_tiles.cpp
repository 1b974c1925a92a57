// Tiled compensate as a user runs it: --tile-size gives the one-tile run's layers byte for
// byte and a valid STL; a bad tile size exits 2, writing nothing.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/cli_run.h"
#include "helpers/mesh_checks.h"

namespace fs = std::filesystem;
using checks::demoFolder;

TEST(CliTiles, TilesGiveTheOneTileLayersByteForByte) {
  // The plain mesh (adaptivity 0, no sharp features), whose tiles are the one tile's
  // triangles; the default (bounded) mesh then gives the same layers and a valid STL.
  const std::string d = demoFolder("cli_tiles");
  const std::string common = "-q compensate " + d +
                             "/frame.stl --at -13,-10 --voxel 0.005 --adaptivity 0 "
                             "--no-sharp-features ";
  for (const char* run : {"one", "tiled"}) {
    const std::string size = std::string(run) == "one" ? "100" : "0.25";
    const auto r = checks::runCli(
        common + "--tile-size " + size + " -o " + d + "/" + run + ".stl --layers " + d + "/" + run +
        ".slc --layer-thickness 0.005 --report " + d + "/" + run + ".json");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(checks::stlSlicerDefects(d + "/" + run + ".stl"), "") << run;
  }
  EXPECT_EQ(checks::slurp(d + "/one.slc"), checks::slurp(d + "/tiled.slc"));
  EXPECT_GT(fs::file_size(d + "/tiled.slc"), 10000u);
  EXPECT_EQ(fs::file_size(d + "/one.stl"), fs::file_size(d + "/tiled.stl"));
  // Both STLs were streamed, in one piece and tile by tile: the same defects found before the
  // repair (each seam vertex examined once), the same triangles and volume.
  const auto one = nlohmann::json::parse(checks::slurp(d + "/one.json"))["output"];
  const auto tiled = nlohmann::json::parse(checks::slurp(d + "/tiled.json"))["output"];
  EXPECT_EQ(one["mesh_defects"]["before_repair"], tiled["mesh_defects"]["before_repair"]);
  EXPECT_EQ(one["triangles"], tiled["triangles"]);
  EXPECT_NEAR(one["volume"].get<double>(), tiled["volume"].get<double>(),
              1e-9 * one["volume"].get<double>());
  // The default mesh, in one tile and in tiles: the volumes agree within 5e-4 (1.3e-4
  // measured, a mean of 0.002 voxel over the frame's 3.2 in^2: the seams' cells are not
  // merged or simplified; the sharp edges make both larger than the plain mesh's bevels).
  for (const char* run : {"bounded_one", "bounded"}) {
    const std::string size = std::string(run) == "bounded" ? "0.25" : "100";
    const auto r =
        checks::runCli("-q compensate " + d + "/frame.stl --at -13,-10 --voxel 0.005 " +
                       "--tile-size " + size + " -o " + d + "/" + run + ".stl --layers " + d + "/" +
                       run + ".slc --layer-thickness 0.005 --report " + d + "/" + run + ".json");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(checks::slurp(d + "/one.slc"), checks::slurp(d + "/" + run + ".slc")) << run;
    EXPECT_EQ(checks::stlSlicerDefects(d + "/" + run + ".stl"), "") << run;
  }
  const auto whole = nlohmann::json::parse(checks::slurp(d + "/bounded_one.json"))["output"];
  const auto bounded = nlohmann::json::parse(checks::slurp(d + "/bounded.json"))["output"];
  EXPECT_LT(bounded["triangles"].get<size_t>(), one["triangles"].get<size_t>() / 5);
  EXPECT_NEAR(whole["volume"].get<double>(), bounded["volume"].get<double>(),
              5e-4 * whole["volume"].get<double>());
}

TEST(CliTiles, BadTileUseExitsTwoAndWritesNothing) {
  const std::string d = demoFolder("cli_tiles_bad");
  const std::string common = "-q compensate " + d + "/frame.stl --at -13,-10 --voxel 0.005 ";
  auto r = checks::runCli(common + "--tile-size -1 -o " + d + "/a.stl");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--tile-size"), std::string::npos) << r.err;
  r = checks::runCli(common + "--tile-size 0 -o " + d + "/b.stl");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--tile-size"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d + "/a.stl"));
  EXPECT_FALSE(fs::exists(d + "/b.stl"));
}

TEST(CliTiles, TheStreamedStlIsRepairedAsTheWholeMeshWriterRepairsIt) {
  // The demo frame at (10, 8) in 0.25 in tiles, plain: its toolpath has two zero-area triangles
  // whose removal also mends two pinched vertices. The STL is streamed tile by tile; a 3MF
  // is still written by the whole-mesh writer: both must find and repair the same.
  const std::string d = demoFolder("cli_tiles_repair");
  const std::string common = "-q compensate " + d +
                             "/frame.stl --at 10,8 --voxel 0.004 --tile-size 0.25 " +
                             "--adaptivity 0 --no-sharp-features ";
  for (const char* out : {"t.stl", "t.3mf"}) {
    const auto r =
        checks::runCli(common + "-o " + d + "/" + out + " --report " + d + "/" + out + ".json");
    ASSERT_EQ(r.code, 0) << r.err;
  }
  const auto stl = nlohmann::json::parse(checks::slurp(d + "/t.stl.json"))["output"];
  const auto mf = nlohmann::json::parse(checks::slurp(d + "/t.3mf.json"))["output"];
  EXPECT_GT(stl["mesh_defects"]["before_repair"]["zero_area_triangles"].get<int>(), 0);
  EXPECT_EQ(stl["mesh_defects"]["before_repair"], mf["mesh_defects"]["before_repair"]);
  EXPECT_EQ(stl["mesh_defects"]["repairs"], mf["mesh_defects"]["repairs"]);
  EXPECT_EQ(stl["triangles"], mf["triangles"]);
  size_t n = 0;
  EXPECT_EQ(checks::stlSlicerDefects(d + "/t.stl", &n), "");
  EXPECT_EQ(n, stl["triangles"].get<size_t>());  // the report counts what is written
}
