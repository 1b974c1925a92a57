// `compensate -o TOOLPATH.3mf` as a user runs it: the same triangles as the STL of the same
// run (read by lib3mf), the unit and metadata STL cannot carry, and Debian's PrusaSlicer
// loading it headless (skipped with a message when prusa-slicer is not installed).
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli/cli_run.h"
#include "helpers/mesh_checks.h"
#include "nuoffset/mesh/read_mesh.h"
#include "nuoffset/mesh/write_3mf.h"

using namespace nuoffset;

TEST(Cli3mf, ToolpathThreeMfHasTheStlTrianglesItsUnitAndLoadsInPrusaSlicer) {
  const std::string d = checks::scratchDir("cli_3mf");
  ASSERT_EQ(checks::shell(std::string(NUOFFSET_CLI) + " -q make-demo " + d), 0);
  const std::string common =
      "-q compensate " + d + "/frame.stl --at -12,9 --rotate 17 --voxel 0.005 ";
  auto r = checks::runCli(common + "-o " + d + "/tp.stl");
  ASSERT_EQ(r.code, 0) << r.err;
  r = checks::runCli(common + "-o " + d + "/tp.3mf --report " + d + "/tp.json");
  ASSERT_EQ(r.code, 0) << r.err;
  ThreeMfInfo info;
  const TriangleMesh m = read3mf(d + "/tp.3mf", &info);
  const TriangleMesh stl = readMesh(d + "/tp.stl");  // merged vertices, same triangle order
  EXPECT_EQ(info.unit, Unit::Inch);
  EXPECT_NE(info.metadata["Description"].find("machine viper-pro-like"), std::string::npos);
  EXPECT_NE(info.metadata["Description"].find("cure model galvo"), std::string::npos);
  EXPECT_NE(info.metadata["Description"].find("voxel 0.005 in"), std::string::npos);
  EXPECT_EQ(info.metadata["Application"], "vdb_nuoffset " NUOFFSET_VERSION);
  ASSERT_EQ(m.triangles.size(), stl.triangles.size());
  double worst = 0;
  for (size_t i = 0; i < m.triangles.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      const Vec3 a = m.vertices[m.triangles[i][size_t(k)]];
      const Vec3 b = stl.vertices[stl.triangles[i][size_t(k)]];
      worst = std::max(worst, length(a - b));
    }
  // lib3mf writes coordinates as decimal text of float precision: within a few float steps.
  EXPECT_LE(worst, 1e-5) << "the same triangles";
  EXPECT_EQ(checks::watertightOutward(m), "");
  std::printf("3MF: %zu triangles, worst vertex difference to the STL %.2e in\n",
              m.triangles.size(), worst);

  if (checks::shell("command -v prusa-slicer >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "prusa-slicer is not installed (Debian package prusa-slicer); not checked";
  const std::string out = d + "/info.txt";
  ASSERT_EQ(checks::shell("prusa-slicer --info " + d + "/tp.3mf >" + out + " 2>/dev/null"), 0);
  std::map<std::string, std::string> said;
  std::istringstream lines(checks::slurp(out));
  std::string line;
  while (std::getline(lines, line)) {
    const size_t eq = line.find(" = ");
    if (eq != std::string::npos) said[line.substr(0, eq)] = line.substr(eq + 3);
  }
  EXPECT_EQ(said["manifold"], "yes");
  EXPECT_EQ(std::stoul(said["number_of_facets"]), m.triangles.size());
  // PrusaSlicer works in millimetres: the inch unit was read and applied.
  const Box3 b = m.bounds();
  EXPECT_NEAR(std::stod(said["size_x"]), 25.4 * (b.max.x - b.min.x), 1e-3);
  EXPECT_NEAR(std::stod(said["size_z"]), 25.4 * (b.max.z - b.min.z), 1e-3);
}

TEST(Cli3mf, AJobWritesEveryToolpathAsThreeMfWithItsOwnUnit) {
  const std::string d = checks::scratchDir("cli_3mf_job");
  ASSERT_EQ(checks::shell(std::string(NUOFFSET_CLI) + " -q make-demo " + d), 0);
  std::ofstream(d + "/job.json")
      << R"({"machine": "viper-pro-like", "output": "out", "voxel": 0.01, "vdb": false,
            "mesh_format": "3mf",
            "parts": [{"file": "cube_1in.stl", "at": [-12, -9], "name": "a"},
                      {"file": "frame.stl", "at": [12, 9], "name": "b", "units": "in"}]})";
  const auto r = checks::runCli("-q job " + d + "/job.json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto report = nlohmann::json::parse(checks::slurp(d + "/out/job_report.json"));
  for (const char* name : {"a", "b"}) {
    EXPECT_FALSE(std::filesystem::exists(d + "/out/" + name + ".stl"));
    const auto& part = report["parts"][name[0] == 'a' ? 0 : 1];
    ThreeMfInfo info;
    const TriangleMesh m = read3mf(d + "/out/" + name + ".3mf", &info);
    EXPECT_EQ(info.unit, Unit::Inch);
    EXPECT_NE(info.objectName.find(name), std::string::npos) << info.objectName;
    EXPECT_EQ(m.triangles.size(), part["output"]["triangles"].get<size_t>()) << name;
    EXPECT_GT(m.triangles.size(), 12u);
    EXPECT_EQ(checks::watertightOutward(m), "");
  }
  std::ofstream(d + "/bad.json")
      << R"({"machine": "viper-pro-like", "output": "out2", "mesh_format": "obj",
            "parts": [{"file": "frame.stl", "at": [0, 0]}]})";
  const auto bad = checks::runCli("job " + d + "/bad.json");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("mesh_format: must be \"stl\" or \"3mf\""), std::string::npos) << bad.err;
  EXPECT_FALSE(std::filesystem::exists(d + "/out2"));
}
