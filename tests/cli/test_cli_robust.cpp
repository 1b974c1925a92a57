// Deterministic and atomic outputs: byte-identical files with 1 and 2 threads and across
// runs; an interrupted run (SIGINT, SIGTERM) exits 130 / 143 and leaves nothing behind; the
// memory estimate covers the run's peak.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/cli_run.h"
#include "helpers/mesh_checks.h"
#include "nuoffset/mesh/primitives.h"
#include "nuoffset/mesh/write_stl.h"

using namespace nuoffset;
namespace fs = std::filesystem;

namespace {

using checks::shell;

std::string bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(CliRobust, OutputsAreByteIdenticalAcrossThreadCountsAndRuns) {
  const std::string d = checks::scratchDir("cli_determinism");
  writeStl(makeFrame({0, 0, 0.2}, {1.0, 0.8, 0.4}, 0.4), d + "/part.stl");
  const std::string runs[3][2] = {{"1", "a"}, {"2", "b"}, {"2", "c"}};
  for (const auto& [threads, tag] : runs) {
    ASSERT_EQ(shell(std::string(NUOFFSET_CLI) + " -q --threads " + threads + " compensate " + d +
                    "/part.stl --at 12,9 --voxel 0.004 -o " + d + "/tp_" + tag + ".stl --vdb " + d +
                    "/tp_" + tag + ".vdb"),
              0);
    ASSERT_EQ(shell(std::string(NUOFFSET_CLI) + " -q --threads " + threads + " simulate " + d +
                    "/tp_" + tag + ".stl --voxel 0.004 -o " + d + "/p_" + tag + ".stl"),
              0);
  }
  for (const char* kind : {"/tp_%s.stl", "/tp_%s.vdb", "/p_%s.stl"}) {
    auto name = [&](const char* tag) {
      char buf[64];
      std::snprintf(buf, sizeof buf, kind, tag);
      return d + buf;
    };
    const std::string a = bytes(name("a"));
    ASSERT_GT(a.size(), 1000u) << name("a");
    EXPECT_TRUE(a == bytes(name("b"))) << name("a") << " differs with 2 threads";
    EXPECT_TRUE(a == bytes(name("c"))) << name("a") << " differs on a repeated run";
  }
}

TEST(CliRobust, TheWholePartEstimateCoversThePeakRss) {
  // The 1 in cube at 0.0025 in, plain (--adaptivity 0 --no-sharp-features): 1.9 M
  // triangles, the writer's checks and, with .vdb and layers, the grids held for them. The
  // estimate the budget is checked against must not be below what the run then takes (it
  // was: 0.89 and 0.65 of the peak), nor far above it. The default mesh is estimated as the
  // plain one (a bounded mesh of voxel-sized features keeps most cells: the Menger sponge,
  // 74% of them), so there it must cover the peak and stay within 3 times it.
  const std::string d = checks::demoFolder("cli_estimate");
  const std::string plain = " --adaptivity 0 --no-sharp-features";
  for (const std::string& extra :
       {plain, plain + " --vdb " + d + "/c.vdb --layers " + d + "/c.slc --layer-thickness 0.01",
        std::string()}) {
    ASSERT_EQ(shell(std::string(NUOFFSET_CLI) + " -q compensate " + d +
                    "/cube_1in.stl --at 0,0 --voxel 0.0025 -o " + d + "/c.stl --report " + d +
                    "/c.json" + extra),
              0);
    const auto r = nlohmann::json::parse(bytes(d + "/c.json"))["memory_bytes"];
    const double estimate = r["estimated_peak"].get<double>(), peak = r["peak_rss"].get<double>();
#ifndef __SANITIZE_ADDRESS__  // AddressSanitizer's shadow memory and quarantine are not counted
    EXPECT_GE(estimate, peak) << extra;
#endif
    EXPECT_LE(estimate, (extra.empty() ? 3.0 : 1.5) * peak) << extra;
    std::printf("[estimate]%s: %.0f MB estimated, %.0f MB peak RSS\n",
                extra.empty()    ? " default mesh"
                : extra == plain ? " plain mesh"
                                 : " plain mesh with .vdb and layers",
                estimate / 1e6, peak / 1e6);
  }
}

TEST(CliRobust, TheCurvedAndSharpFeaturesEstimatesCoverTheirPeaks) {
  // A sphere is curved everywhere: its mesh has 1.5 times the triangles per unit of area of
  // an axis-aligned part (2.9 per voxel face, where the estimate counted 2.2 and stayed 3%
  // under the peak), and every leaf of the erosion's Hermite normals is a full leaf, held by
  // sharp features through the mesh's stage (not counted before either). Both runs are
  // at adaptivity 0, whose mesh the estimate counts.
  const std::string d = checks::scratchDir("cli_estimate_sharp");
  writeStl(makeSphere({0, 0, 0.4}, 0.4, 6), d + "/sphere.stl");
  double estimates[2] = {0, 0}, peaks[2] = {0, 0};
  for (int sharp = 0; sharp < 2; ++sharp) {
    const std::string flag =
        std::string(" --adaptivity 0") + (sharp ? " --sharp-features" : " --no-sharp-features");
    ASSERT_EQ(shell(std::string(NUOFFSET_CLI) + " -q compensate " + d +
                    "/sphere.stl --at 3,3 --voxel 0.002 -o " + d + "/s.stl --report " + d +
                    "/s.json" + flag),
              0);
    const auto r = nlohmann::json::parse(bytes(d + "/s.json"))["memory_bytes"];
    estimates[sharp] = r["estimated_peak"].get<double>();
    peaks[sharp] = r["peak_rss"].get<double>();
#ifndef __SANITIZE_ADDRESS__  // AddressSanitizer's shadow memory and quarantine are not counted
    EXPECT_GE(estimates[sharp], peaks[sharp]) << flag;
#endif
    EXPECT_LE(estimates[sharp], 1.5 * peaks[sharp]) << flag;
    std::printf("[estimate] sphere%s: %.0f MB estimated, %.0f MB peak RSS\n", flag.c_str(),
                estimates[sharp] / 1e6, peaks[sharp] / 1e6);
  }
#ifndef __SANITIZE_ADDRESS__
  EXPECT_GE(estimates[1] - estimates[0], peaks[1] - peaks[0]) << "the normals' share";
#endif
}

bool leftovers(const std::string& d, const std::string& keep) {
  for (const auto& e : fs::directory_iterator(d))
    if (e.path().filename() != keep) return true;
  return false;
}

TEST(CliRobust, InterruptedRunsExitWithTheSignalAndLeaveNoFiles) {
  const std::string d = checks::scratchDir("cli_interrupt");
  writeStl(makeBox({0, 0, 0.5}, {2, 2, 1}), d + "/part.stl");
  const std::string job = std::string(NUOFFSET_CLI) + " -q compensate " + d +
                          "/part.stl --at 5,5 --voxel 0.002 -o " + d + "/tp.stl --vdb " + d +
                          "/tp.vdb --report " + d + "/r.json";
  // SIGINT while computing.
  EXPECT_EQ(shell("timeout --preserve-status -s INT 2 " + job), 130);
  EXPECT_FALSE(leftovers(d, "part.stl"));
  // SIGTERM while a finished temporary file waits to be renamed (test hook): the handler
  // removes it.
  EXPECT_EQ(shell("NUOFFSET_TEST_PAUSE_BEFORE_RENAME=60 timeout --preserve-status -s TERM 8 " +
                  std::string(NUOFFSET_CLI) + " -q compensate " + d +
                  "/part.stl --at 5,5 --voxel 0.01 -o " + d + "/tp.stl"),
            143);
  EXPECT_FALSE(leftovers(d, "part.stl"));
}

}  // namespace
