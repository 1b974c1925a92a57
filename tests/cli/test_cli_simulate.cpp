// simulate and evaluate as a user runs them: outputs, the accuracy picture, bad inputs.
#include <gtest/gtest.h>
#include <png.h>
#include <unistd.h>

#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "cli/cli_run.h"
#include "helpers/mesh_checks.h"
#include "nuoffset/layers/cli_file.h"
#include "nuoffset/mesh/primitives.h"
#include "nuoffset/mesh/read_mesh.h"
#include "nuoffset/mesh/write_stl.h"

using namespace nuoffset;
namespace fs = std::filesystem;

namespace {

int runCli(const std::string& args, std::string* err = nullptr) {
  checks::CliRun r = checks::runCli(args);
  if (err) *err = r.err;
  return r.code;
}

TEST(CliSimulate, ToolpathOfACubePredictsTheCube) {
  const std::string d = checks::scratchDir("cli_simulate");
  writeStl(makeBox({0, 0, 0.25}, {0.5, 0.5, 0.5}), d + "/cube.stl");
  std::string err;
  ASSERT_EQ(runCli("-q compensate " + d + "/cube.stl --at 14,11.5 --voxel 0.004 -o " + d +
                       "/tp.stl --vdb " + d + "/tp.vdb",
                   &err),
            0)
      << err;
  // From the STL and from the .vdb's toolpath grid: the predicted part is the target again
  // (rounded along convex edges, so its bounds are the cube's).
  for (const std::string in : {"/tp.stl", "/tp.vdb"}) {
    ASSERT_EQ(
        runCli("-q simulate " + d + in + " -o " + d + "/pred.stl --vdb " + d + "/pred.vdb", &err),
        0)
        << in << "\n"
        << err;
    const TriangleMesh p = readMesh(d + "/pred.stl");
    EXPECT_EQ(checks::watertightOutward(p), "") << in;
    const Box3 b = p.bounds();
    EXPECT_NEAR(b.min.x, 13.75, 0.0015) << in;
    EXPECT_NEAR(b.max.x, 14.25, 0.0015) << in;
    EXPECT_NEAR(b.min.y, 11.25, 0.0015) << in;
    EXPECT_NEAR(b.max.y, 11.75, 0.0015) << in;
    EXPECT_NEAR(b.min.z, 0.0, 0.0015) << in;
    EXPECT_NEAR(b.max.z, 0.5, 0.0015) << in;
  }
  openvdb::initialize();
  openvdb::io::File file(d + "/pred.vdb");
  file.open();
  std::set<std::string> names;
  for (auto it = file.beginName(); it != file.endName(); ++it) names.insert(*it);
  EXPECT_EQ(names, (std::set<std::string>{"predicted", "toolpath"}));
  auto g = file.readGrid("predicted");
  EXPECT_EQ(g->getGridClass(), openvdb::GRID_LEVEL_SET);
  EXPECT_EQ(g->metaValue<std::string>("simulation"), "continuous");
  file.close();
  // Layered at 0.004 in: the top is the last drawn plane at or below 0.5.
  ASSERT_EQ(runCli("-q simulate " + d + "/tp.stl --layered 0.004 -o " + d + "/layered.stl", &err),
            0)
      << err;
  const TriangleMesh layered = readMesh(d + "/layered.stl");
  EXPECT_EQ(checks::watertightOutward(layered), "");
  EXPECT_LE(layered.bounds().max.z, 0.5 + 0.0005);
  // Sharp features are the default: --sharp-features gives the same bytes as no flag (the
  // last prediction above, from the .vdb); --no-sharp-features another mesh with the same
  // bounds, valid. --sharp-features is refused with --layered, nothing written.
  ASSERT_EQ(runCli("-q simulate " + d + "/tp.vdb --sharp-features -o " + d + "/sharp.stl", &err), 0)
      << err;
  EXPECT_TRUE(checks::slurp(d + "/sharp.stl") == checks::slurp(d + "/pred.stl"));
  ASSERT_EQ(runCli("-q simulate " + d + "/tp.vdb --no-sharp-features -o " + d + "/plain.stl", &err),
            0)
      << err;
  EXPECT_FALSE(checks::slurp(d + "/plain.stl") == checks::slurp(d + "/sharp.stl"));
  const TriangleMesh plain = readMesh(d + "/plain.stl");
  EXPECT_EQ(checks::watertightOutward(plain), "");
  EXPECT_NEAR(plain.bounds().max.z, 0.5, 0.0015);
  EXPECT_NEAR(plain.bounds().min.x, 13.75, 0.0015);
  EXPECT_EQ(
      runCli("-q simulate " + d + "/tp.stl --sharp-features --layered 0.004 -o " + d + "/bad.stl",
             &err),
      2);
  EXPECT_NE(err.find("--sharp-features"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(d + "/bad.stl"));
}

/// Pixels of a PNG as RGB (libpng's simplified API), or empty on failure.
std::vector<uint8_t> readPng(const std::string& path, int& w, int& h) {
  png_image img{};
  img.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&img, path.c_str())) return {};
  img.format = PNG_FORMAT_RGB;
  std::vector<uint8_t> px(PNG_IMAGE_SIZE(img));
  if (!png_image_finish_read(&img, nullptr, px.data(), 0, nullptr)) return {};
  w = int(img.width), h = int(img.height);
  return px;
}

TEST(CliEvaluate, ReportPictureAndGrids) {
  const std::string d = checks::scratchDir("cli_evaluate");
  writeStl(makeBox({0, 0, 0.3}, {0.6, 0.6, 0.6}), d + "/cube.stl");
  std::string err;
  ASSERT_EQ(runCli("-q evaluate " + d + "/cube.stl " + d + "/cube.stl --at 14.5,12 --at 0,0 " +
                       "--voxel 0.004 --report " + d + "/r.json --png " + d + "/map.png --vdb " +
                       d + "/dev.vdb",
                   &err),
            0)
      << err;
  std::ifstream in(d + "/r.json");
  const auto j = nlohmann::json::parse(in);
  for (const char* m : {"uniform", "compensated"})
    for (const char* k : {"max_abs", "rms"}) EXPECT_TRUE(j[m]["faces"][k].is_number()) << m << k;
  EXPECT_GT(j["uniform"]["faces"]["max_abs"].get<double>(), 0.002);  // the corner part
  EXPECT_LT(j["compensated"]["faces"]["max_abs"].get<double>(), 0.0004);
  ASSERT_EQ(j["parts"].size(), 2u);
  const auto& corner = j["parts"][0];
  EXPECT_TRUE(corner["uniform"]["groups"].contains("walls"));
  EXPECT_TRUE(corner["uniform"]["groups"].contains("down_facing"));
  EXPECT_GT(corner["edge_zone_width"].get<double>(), 0.015);
  EXPECT_NEAR(corner["summary"]["left_wall_offset"].get<double>(), 0.0054, 0.0005);
  EXPECT_LT(j["parts"][1]["uniform"]["faces"]["max_abs"].get<double>(), 0.0004);  // centre

  int w = 0, h = 0;
  const std::vector<uint8_t> px = readPng(d + "/map.png", w, h);
  ASSERT_FALSE(px.empty());
  EXPECT_GE(w, 800);
  EXPECT_GE(h, 500);
  // Legible content: many colours, the diverging map's red and blue ends (errors of both
  // signs at the corner part), the heat map's dark and yellow ends, and black text.
  std::set<uint32_t> colours;
  bool red = false, blue = false, dark = false, yellow = false, ink = false;
  for (size_t i = 0; i + 2 < px.size(); i += 3) {
    const int r = px[i], g = px[i + 1], b = px[i + 2];
    colours.insert(uint32_t(r) << 16 | g << 8 | b);
    red |= r > 200 && g < 140 && b < 120;
    blue |= b > 150 && r < 110;
    dark |= r < 90 && g < 40 && b > 70;
    yellow |= r > 230 && g > 210 && b < 80;
    ink |= r < 40 && g < 40 && b < 40;
  }
  EXPECT_GT(colours.size(), 200u);
  EXPECT_TRUE(red && blue && dark && yellow && ink) << red << blue << dark << yellow << ink;

  openvdb::initialize();
  openvdb::io::File file(d + "/dev.vdb");
  file.open();
  std::set<std::string> names;
  for (auto it = file.beginName(); it != file.endName(); ++it) names.insert(*it);
  file.close();
  EXPECT_EQ(names, (std::set<std::string>{"deviation_1", "deviation_uniform_1", "deviation_2",
                                          "deviation_uniform_2"}));
}

TEST(CliEvaluate, BadInvocationsExitTwoAndWriteNothing) {
  const std::string d = checks::scratchDir("cli_evaluate_bad");
  writeStl(makeBox({0, 0, 0.3}, {0.6, 0.6, 0.6}), d + "/cube.stl");
  { std::ofstream(d + "/junk.vdb") << "not a vdb"; }
  struct Case {
    std::string args, needle;
  };
  const Case cases[] = {
      {"evaluate " + d + "/cube.stl --at 1,1 --at 2,2 --report " + d + "/r.json", "one --at per"},
      {"evaluate " + d + "/cube.stl --at 1 --report " + d + "/r.json", "--at"},
      {"evaluate " + d + "/cube.stl --at 100,0 --report " + d + "/r.json", "leaves the platform"},
      {"simulate " + d + "/junk.vdb -o " + d + "/p.stl", "junk.vdb"},
      {"simulate " + d + "/cube.stl --layered -1 -o " + d + "/p.stl", "--layered"},
  };
  for (const Case& c : cases) {
    std::string err;
    EXPECT_EQ(runCli(c.args, &err), 2) << c.args << "\n" << err;
    EXPECT_NE(err.find(c.needle), std::string::npos) << c.args << "\n" << err;
  }
  size_t files = 0;
  for (const auto& e : fs::directory_iterator(d)) ++files, (void)e;
  EXPECT_EQ(files, 2u);  // cube.stl and junk.vdb only
}

}  // namespace

namespace {

TEST(CliLayers, CompensateLayersAndSliceAgree) {
  const std::string d = checks::scratchDir("cli_layers");
  writeStl(makeFrame({0, 0, 0.2}, {1.0, 0.8, 0.4}, 0.4), d + "/frame.stl");
  fs::create_directory(d + "/svg");
  std::string err;
  ASSERT_EQ(runCli("-q compensate " + d + "/frame.stl --at 12,9 --voxel 0.004 -o " + d +
                       "/tp.stl --vdb " + d + "/tp.vdb --layers " + d +
                       "/a.cli --layer-thickness 0.004 --svg " + d + "/svg",
                   &err),
            0)
      << err;
  ASSERT_EQ(runCli("-q slice " + d + "/tp.vdb -o " + d +
                       "/b.cli --layer-thickness 0.004 --cli-format binary",
                   &err),
            0)
      << err;
  const LayerFile a = readCliFile(d + "/a.cli"), b = readCliFile(d + "/b.cli");
  EXPECT_FALSE(a.binary);
  EXPECT_TRUE(b.binary);
  EXPECT_DOUBLE_EQ(a.unitsMm, 25.4);
  ASSERT_GT(a.layers.size(), 80u);
  ASSERT_EQ(a.layers.size(), b.layers.size());
  double worst = 0;
  for (size_t i = 0; i < a.layers.size(); ++i) {
    EXPECT_NEAR(a.layers[i].z, b.layers[i].z, 1e-6);
    ASSERT_EQ(a.layers[i].contours.size(), 2u);  // the frame: outer contour and its hole
    // The .vdb holds the renormalized toolpath (sdfToSdf), whose zero crossing moves a little
    // against the eroded field that compensate slices (measured: up to 0.3% of the area).
    const double rel =
        std::fabs(layerArea(a.layers[i]) - layerArea(b.layers[i])) / layerArea(a.layers[i]);
    worst = std::max(worst, rel);
  }
  std::printf("compensate --layers vs slice of the .vdb: worst layer area difference %.3f%%\n",
              100 * worst);
  EXPECT_LT(worst, 0.005);
  size_t svgs = 0;
  for (const auto& e : fs::directory_iterator(d + "/svg")) svgs += e.path().extension() == ".svg";
  EXPECT_EQ(svgs, a.layers.size());
  // --layers without a thickness is refused before any work.
  EXPECT_EQ(
      runCli("compensate " + d + "/frame.stl --at 12,9 -o " + d + "/x.stl --layers " + d + "/x.cli",
             &err),
      2);
  EXPECT_NE(err.find("--layer-thickness"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(d + "/x.stl"));
}

}  // namespace
