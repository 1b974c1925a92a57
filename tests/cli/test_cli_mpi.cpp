// `mpirun -np 2 vdb_nuoffset job`: the parts spread over two ranks, and the tiles of a part
// over the budget shared by them, give the one-process run's files byte for byte; ranks
// given different job files stop with exit 2 and write nothing.
// Skipped when the build has no MPI.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "cli/cli_run.h"
#include "helpers/mesh_checks.h"

namespace fs = std::filesystem;

namespace {

#ifdef NUOFFSET_MPIRUN
/// mpirun with two ranks on this one machine (as root too: CI runs as root).
std::string mpirun() {
  return std::string("OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 ") +
         NUOFFSET_MPIRUN + " --oversubscribe";
}
#endif

/// Four demo parts; @a layers is the job's layer file (.cli: one merged file; .slc: per part).
void writeJob(const std::string& path, const std::string& layers) {
  std::ofstream(path) << R"({"machine": "viper-pro-like", "output": "out", "voxel": 0.006,
      "layers": {"file": ")" +
                             layers + R"(", "thickness": 0.03},
      "parts": [{"file": "frame.stl", "at": [-13, -10]}, {"file": "cube_1in.stl", "at": [10, 8]},
                {"file": "frame.stl", "at": [5, -3], "rotate": 30},
                {"file": "cube_1in.stl", "at": [0, 0]}]})";
}

}  // namespace

TEST(CliMpi, TwoRanksWriteTheOneProcessFilesByteForByte) {
#ifndef NUOFFSET_MPIRUN
  GTEST_SKIP() << "built without MPI (install libopenmpi-dev openmpi-bin)";
#else
  const std::string d = checks::demoFolder("cli_mpi");
  for (const char* layers : {"platform.cli", "platform.slc"}) {
    writeJob(d + "/job.json", layers);
    const std::string one = d + "/one", two = d + "/two";
    fs::remove_all(one);
    fs::remove_all(two);
    ASSERT_EQ(checks::shell(std::string(NUOFFSET_CLI) + " -q job " + d + "/job.json -o " + one), 0);
    ASSERT_EQ(checks::shell(mpirun() + " -np 2 " + NUOFFSET_CLI + " -q job " + d + "/job.json -o " +
                            two + " 2>" + d + "/mpi.err"),
              0)
        << checks::slurp(d + "/mpi.err");
    size_t compared = 0;
    for (const auto& e : fs::directory_iterator(one)) {
      const std::string name = e.path().filename();
      if (name == "job_report.json") continue;
      ASSERT_TRUE(fs::exists(two + "/" + name)) << layers << ": " << name;
      EXPECT_EQ(checks::slurp(one + "/" + name), checks::slurp(two + "/" + name))
          << layers << ": " << name;
      ++compared;
    }
    // 4 STL, 4 .vdb, and the CLI file or 4 SLC files.
    EXPECT_EQ(compared, std::string(layers) == "platform.cli" ? 9u : 12u) << layers;
    size_t entries = 0;
    for ([[maybe_unused]] const auto& e : fs::directory_iterator(two)) ++entries;
    EXPECT_EQ(entries, compared + 1) << "only the outputs and the report";
    const auto rep = nlohmann::json::parse(checks::slurp(two + "/job_report.json"));
    EXPECT_EQ(rep["ranks"], 2);
    std::set<int> ranks;
    for (const auto& p : rep["parts"]) {
      ranks.insert(p["rank"].get<int>());
      EXPECT_EQ(p["output"]["file"].get<std::string>().rfind(two, 0), 0u) << p["output"]["file"];
    }
    EXPECT_EQ(ranks, (std::set<int>{0, 1})) << "both ranks compensated parts";
  }
#endif
}

TEST(CliMpi, TwoRanksShareTheTilesOfAPartOverTheBudgetByteForByte) {
#ifndef NUOFFSET_MPIRUN
  GTEST_SKIP() << "built without MPI (install libopenmpi-dev openmpi-bin)";
#else
  // Under a 0.3 GiB budget per rank the frame at 0.003 in runs in tiles: both ranks
  // compute some of them and rank 0 writes it; the cube fits and goes whole to one rank.
  const std::string d = checks::demoFolder("cli_mpi_tiles");
  std::ofstream(d + "/job.json") << R"({"machine": "viper-pro-like", "output": "out",
      "voxel": 0.003, "layers": {"file": "platform.cli", "thickness": 0.03},
      "parts": [{"file": "frame.stl", "at": [-13, -10]},
                {"file": "cube_1in.stl", "at": [10, 8], "voxel": 0.012}]})";
  const std::string one = d + "/one", two = d + "/two", flags = " -q --memory-budget 0.3 job ";
  ASSERT_EQ(checks::shell(std::string(NUOFFSET_CLI) + flags + d + "/job.json -o " + one), 0);
  ASSERT_EQ(checks::shell(mpirun() + " -np 2 " + NUOFFSET_CLI + flags + d + "/job.json -o " + two +
                          " 2>" + d + "/mpi.err"),
            0)
      << checks::slurp(d + "/mpi.err");
  for (const char* name :
       {"frame.stl", "frame.vdb", "cube_1in.stl", "cube_1in.vdb", "platform.cli"})
    EXPECT_TRUE(checks::slurp(one + "/" + name) == checks::slurp(two + "/" + name)) << name;
  EXPECT_EQ(checks::stlSlicerDefects(two + "/frame.stl"), "");
  const auto rep = nlohmann::json::parse(checks::slurp(two + "/job_report.json"));
  const auto& frame = rep["parts"][0];
  ASSERT_TRUE(frame["resolution"]["tiles"].is_object()) << frame["resolution"].dump();
  EXPECT_GE(frame["resolution"]["tiles"]["count"].get<int>(), 4);
  EXPECT_EQ(frame["rank"], nlohmann::json::array({0, 1})) << "the tiles are shared";
  EXPECT_TRUE(rep["parts"][1]["rank"].is_number()) << "a part that fits runs on one rank";
  EXPECT_TRUE(rep["parts"][1]["resolution"]["tiles"].is_null());
#endif
}

TEST(CliMpi, RanksGivenDifferentJobFilesExitTwoAndWriteNothing) {
#ifndef NUOFFSET_MPIRUN
  GTEST_SKIP() << "built without MPI (install libopenmpi-dev openmpi-bin)";
#else
  const std::string d = checks::demoFolder("cli_mpi_bad");
  writeJob(d + "/a.json", "platform.cli");
  writeJob(d + "/b.json", "other.cli");
  const int code = checks::shell(mpirun() + " -np 1 " + NUOFFSET_CLI + " -q job " + d +
                                 "/a.json -o " + d + "/out : -np 1 " + NUOFFSET_CLI + " -q job " +
                                 d + "/b.json -o " + d + "/out 2>" + d + "/mpi.err");
  const std::string err = checks::slurp(d + "/mpi.err");
  EXPECT_EQ(code, 2) << err;
  EXPECT_NE(err.find("rank 1 of 2 was given a different job"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(d + "/out"));
  // Under mpirun only `job` runs: anything else would have every rank write the same file.
  const int other =
      checks::shell(mpirun() + " -np 2 " + NUOFFSET_CLI + " -q compensate " + d +
                    "/frame.stl --at 0,0 --voxel 0.01 -o " + d + "/t.stl 2>" + d + "/mpi2.err");
  EXPECT_EQ(other, 2) << checks::slurp(d + "/mpi2.err");
  EXPECT_NE(checks::slurp(d + "/mpi2.err").find("only `job`"), std::string::npos);
  EXPECT_FALSE(fs::exists(d + "/t.stl"));
#endif
}
