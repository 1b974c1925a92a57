// `vdb_nuoffset job` as a user runs it: a 12-part platform against single-part runs, bad job
// files, the memory budget, dry runs, calibration tables from the command line.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>

#include "cli/cli_run.h"
#include "helpers/mesh_checks.h"
#include "nuoffset/layers/cli_file.h"
#include "nuoffset/mesh/primitives.h"
#include "nuoffset/mesh/write_stl.h"

using namespace nuoffset;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using checks::filesIn;
using checks::slurp;

json readJson(const std::string& path) {
  return json::parse(slurp(path));
}

struct PartSpec {
  const char* file;
  double x, y, rotate;
};

// Twelve parts over the viper-pro-like platform (30 x 25 in): centre, corners, edges.
const PartSpec kParts[12] = {
    {"cube_1in.stl", 0, 0, 0},       {"cube_1in.stl", 14, 11.5, 0},
    {"cube_1in.stl", -14, 11.5, 15}, {"cube_1in.stl", -14, -11.5, 0},
    {"cube_1in.stl", 14, -11.5, 30}, {"frame.stl", 7, 0, 0},
    {"frame.stl", -7, 0, 45},        {"frame.stl", 0, 11.5, 0},
    {"frame.stl", 0, -11.5, 0},      {"cube_1in.stl", 7, 6, 0},
    {"frame.stl", -7, -6, 90},       {"cube_1in.stl", 7, -6, 60},
};
constexpr double kVoxel = 0.005, kLayer = 0.02;

/// kParts as a job file's "parts", in a fresh folder @a name with the demo parts in it.
json twelveParts(const std::string& name, std::string& dir) {
  dir = checks::scratchDir(name);
  EXPECT_EQ(checks::shell(std::string(NUOFFSET_CLI) + " -q make-demo " + dir), 0);
  json parts = json::array();
  for (const PartSpec& p : kParts)
    parts.push_back({{"file", p.file}, {"at", {p.x, p.y}}, {"rotate", p.rotate}});
  return parts;
}

}  // namespace

TEST(CliJob, TwelvePartsMatchSinglePartRuns) {
  std::string d;
  const json parts = twelveParts("cli_job_12", d);
  const json job = {{"machine", "viper-pro-like"},
                    {"output", "out"},
                    {"voxel", kVoxel},
                    {"layers", {{"file", "platform.cli"}, {"thickness", kLayer}}},
                    {"parts", parts}};
  std::ofstream(d + "/job.json") << job.dump(2);
  const auto r = checks::runCli("--memory-budget 1 job " + d + "/job.json");
  ASSERT_EQ(r.code, 0) << r.err;
  const json rep = readJson(d + "/out/job_report.json");
  ASSERT_EQ(rep["parts"].size(), 12u);
  const double budget = rep["memory_bytes"]["budget"].get<double>();
  EXPECT_EQ(budget, double(size_t(1) << 30));
  EXPECT_LE(rep["memory_bytes"]["max_estimated_concurrent"].get<double>(), budget);
  EXPECT_LE(rep["memory_bytes"]["peak_rss"].get<double>(), budget);
  std::printf("[job 12 parts] %.1f s, at most %d parts at once, peak RSS %.0f MiB (budget 1 GiB)\n",
              rep["total_seconds"].get<double>(), rep["max_concurrent_parts"].get<int>(),
              rep["memory_bytes"]["peak_rss"].get<double>() / (1 << 20));
  const LayerFile platform = readCliFile(d + "/out/platform.cli");
  ASSERT_EQ(platform.labels.size(), 12u);

  double worstRelative = 0, singleSeconds = 0;
  size_t comparedPoints = 0;
  for (size_t i = 0; i < 12; ++i) {
    const PartSpec& p = kParts[i];
    const std::string name = rep["parts"][i]["name"].get<std::string>();
    EXPECT_EQ(platform.labels[i], (std::pair<int, std::string>{int(i + 1), name}));
    const std::string s = d + "/single_" + std::to_string(i);
    char args[512];
    std::snprintf(args, sizeof args,
                  "-q compensate %s/%s --at %g,%g --rotate %g --voxel %g -o %s.stl --report "
                  "%s.json --layers %s.cli --layer-thickness %g",
                  d.c_str(), p.file, p.x, p.y, p.rotate, kVoxel, s.c_str(), s.c_str(), s.c_str(),
                  kLayer);
    ASSERT_EQ(checks::shell(std::string(NUOFFSET_CLI) + " " + args), 0) << args;
    // The toolpath meshes: identical triangles (the 80-byte STL header names the part).
    const std::string a = slurp(d + "/out/" + name + ".stl"), b = slurp(s + ".stl");
    ASSERT_GT(a.size(), 84u);
    EXPECT_EQ(a.substr(80), b.substr(80)) << name;
    // The report: the same figures as the single run's.
    const json single = readJson(s + ".json");
    singleSeconds += single["total_seconds"].get<double>();
    EXPECT_EQ(rep["parts"][i]["output"]["triangles"], single["output"]["triangles"]) << name;
    EXPECT_EQ(rep["parts"][i]["offset_distance"]["walls"]["max"],
              single["offset_distance"]["walls"]["max"])
        << name;
    EXPECT_EQ(rep["parts"][i]["input"]["bounds"], single["input"]["bounds"]) << name;
    // The contours of label i + 1 against the single run's, layer by layer.
    const LayerFile one = readCliFile(s + ".cli");
    size_t layersWithPart = 0;
    for (const Layer& L : platform.layers) {
      std::vector<const Contour*> mine;
      for (const Contour& c : L.contours)
        if (c.part == int(i + 1)) mine.push_back(&c);
      if (mine.empty()) continue;
      ++layersWithPart;
      const Layer* match = nullptr;
      for (const Layer& M : one.layers)
        if (std::fabs(M.z - L.z) <= 1e-9 * std::max(1.0, std::fabs(L.z))) match = &M;
      ASSERT_NE(match, nullptr) << name << " z " << L.z;
      ASSERT_EQ(match->contours.size(), mine.size()) << name << " z " << L.z;
      for (size_t c = 0; c < mine.size(); ++c) {
        ASSERT_EQ(mine[c]->points.size(), match->contours[c].points.size());
        for (size_t k = 0; k < mine[c]->points.size(); ++k) {
          const Point2 &u = mine[c]->points[k], &v = match->contours[c].points[k];
          worstRelative =
              std::max({worstRelative, std::fabs(u.x - v.x) / std::max(1.0, std::fabs(v.x)),
                        std::fabs(u.y - v.y) / std::max(1.0, std::fabs(v.y))});
          ++comparedPoints;
        }
      }
    }
    EXPECT_EQ(layersWithPart, one.layers.size()) << name;
  }
  std::printf(
      "[job 12 parts] %zu contour points compared, worst relative difference %.3g; single runs "
      "%.1f s in all\n",
      comparedPoints, worstRelative, singleSeconds);
  EXPECT_GT(comparedPoints, 2000u);
  EXPECT_LE(worstRelative, 1e-6);
}

TEST(CliJob, TwelvePartsBoundedAndSimplifiedAreAFewPercentOfTheTriangles) {
  // Issue 15's platform line, as a job: the same 12 parts with the defaults (sharp features,
  // the bound a tenth of a voxel) against adaptivity 0 without sharp features: at most 5% of
  // the triangles in all, every part measured within the bound off its sharp features, every
  // file valid as a slicer reads it.
  std::string d;
  const json parts = twelveParts("cli_job_12_bounded", d);
  const double bound = 0.1 * kVoxel;
  size_t totals[2] = {0, 0};
  for (int bounded = 0; bounded < 2; ++bounded) {
    json job = {{"machine", "viper-pro-like"},
                {"output", bounded ? "bounded" : "plain"},
                {"voxel", kVoxel},
                {"parts", parts}};
    if (!bounded) job["sharp_features"] = false, job["adaptivity"] = 0;  // else the defaults
    const std::string file = d + (bounded ? "/bounded.json" : "/plain.json");
    std::ofstream(file) << job.dump(2);
    const auto r = checks::runCli("job " + file);
    ASSERT_EQ(r.code, 0) << r.err;
    const json rep = readJson(d + (bounded ? "/bounded" : "/plain") + "/job_report.json");
    ASSERT_EQ(rep["parts"].size(), 12u);
    for (const json& part : rep["parts"]) {
      const std::string name = part["name"].get<std::string>();
      totals[bounded] += part["output"]["triangles"].get<size_t>();
      if (!bounded) continue;
      EXPECT_LE(part["output"]["deviation"]["max"].get<double>(), bound) << name;
      EXPECT_TRUE(part["output"]["mesh"]["simplification"]["kept"].get<bool>()) << name;
      size_t n = 0;
      EXPECT_EQ(checks::stlSlicerDefects(d + "/bounded/" + name + ".stl", &n), "") << name;
      EXPECT_EQ(n, part["output"]["triangles"].get<size_t>()) << name;
    }
  }
  std::printf("[job 12 parts, bounded] %zu triangles against %zu at adaptivity 0 (%.2f%%)\n",
              totals[1], totals[0], 100.0 * double(totals[1]) / double(totals[0]));
  EXPECT_LE(totals[1], totals[0] / 20);
}

TEST(CliJob, BadJobFilesExitTwoNameTheJsonPathAndWriteNothing) {
  const std::string d = checks::scratchDir("cli_job_bad");
  ASSERT_EQ(checks::shell(std::string(NUOFFSET_CLI) + " -q make-demo " + d), 0);
  { std::ofstream(d + "/junk.stl") << "solid junk\nthis is not a facet\n"; }
  struct Case {
    std::string name, parts, needle;
  };
  const Case cases[] = {
      {"unknown_key", R"([{"file": "cube_1in.stl", "at": [0, 0], "spin": 3}])",
       "parts[0].spin: unknown key"},
      {"missing_file", R"([{"file": "cube_1in.stl"}, {"file": "nope.stl"}])", "parts[1].file: '"},
      {"off_platform", R"([{"file": "cube_1in.stl", "at": [0, 0]},
                          {"file": "cube_1in.stl", "at": [14.8, 0]}])",
       "parts[1] ('cube_1in_2'): "},
      {"overlap", R"([{"file": "cube_1in.stl", "at": [0, 0]},
                     {"file": "frame.stl", "at": [0.5, 0.5]}])",
       "parts[1] ('frame') overlaps parts[0] ('cube_1in')"},
      {"bad_mesh", R"([{"file": "cube_1in.stl", "at": [0, 0]}, {"file": "junk.stl"}])",
       "parts[1] ('junk'): "},
  };
  for (const Case& c : cases) {
    const std::string job = d + "/" + c.name + ".json";
    std::ofstream(job) << R"({"machine": "viper-pro-like", "output": "out_)" << c.name
                       << R"(", "voxel": 0.005, "parts": )" << c.parts << "}";
    const auto r = checks::runCli("job " + job);
    EXPECT_EQ(r.code, 2) << c.name << "\n" << r.err;
    EXPECT_NE(r.err.find(c.name + ".json: "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(c.needle), std::string::npos) << c.name << "\n" << r.err;
    EXPECT_FALSE(fs::exists(d + "/out_" + c.name)) << c.name << ": output written";
  }
  // Too large for the budget: refused (exit 3) before any output, naming the part.
  std::ofstream(d + "/big.json")
      << R"({"machine": "viper-pro-like", "output": "out_big", "voxel": 0.0005,
             "parts": [{"file": "cube_1in.stl", "at": [0, 0]}]})";
  const auto big = checks::runCli("--memory-budget 0.5 job " + d + "/big.json");
  EXPECT_EQ(big.code, 3) << big.err;
  EXPECT_NE(big.err.find("parts[0] ('cube_1in')"), std::string::npos) << big.err;
  EXPECT_FALSE(fs::exists(d + "/out_big"));
  // A dry run validates and plans, and writes nothing.
  const auto dry = checks::runCli("--memory-budget 30 job --dry-run " + d + "/big.json");
  EXPECT_EQ(dry.code, 0) << dry.err;
  EXPECT_FALSE(fs::exists(d + "/out_big"));
  EXPECT_EQ(filesIn(d), 4u + 5u + 1u);  // demo parts (3) + junk.stl, 5 bad jobs, big.json
}

TEST(CliJob, CalibrationTableFromTheCommandLine) {
  // make-table writes the analytic model as a table; compensating with it gives the same
  // toolpath as the analytic model to well within a voxel (offsets in the reports).
  const std::string d = checks::scratchDir("cli_job_table");
  ASSERT_EQ(checks::shell(std::string(NUOFFSET_CLI) + " -q make-demo " + d), 0);
  auto r = checks::runCli("make-table --spacing 1 -o " + d + "/table.csv");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string common = " --at 13,10.5 --voxel 0.004 " + d + "/cube_1in.stl";
  r = checks::runCli("compensate" + common + " -o " + d + "/g.stl --report " + d + "/g.json");
  ASSERT_EQ(r.code, 0) << r.err;
  r = checks::runCli("compensate" + common + " --calibration-table " + d + "/table.csv -o " + d +
                     "/t.stl --report " + d + "/t.json");
  ASSERT_EQ(r.code, 0) << r.err;
  const json g = readJson(d + "/g.json"), t = readJson(d + "/t.json");
  EXPECT_EQ(t["machine"]["model"], "table");
  for (const char* group : {"walls", "down_facing"})
    EXPECT_NEAR(t["offset_distance"][group]["mean"].get<double>(),
                g["offset_distance"][group]["mean"].get<double>(), 0.05 * 0.004)
        << group;
  // Outside the table: refused with exit 2, naming the part file and the table.
  std::ofstream(d + "/small.csv") << "x,y,a,b,c,wx,wy,wz\n0,0,0.005,0.005,0.015,0,0,1\n"
                                     "2,0,0.005,0.005,0.015,0,0,1\n0,2,0.005,0.005,0.015,0,0,1\n"
                                     "2,2,0.005,0.005,0.015,0,0,1\n";
  r = checks::runCli("compensate" + common + " --calibration-table " + d + "/small.csv -o " + d +
                     "/x.stl");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("cube_1in.stl"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("small.csv"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d + "/x.stl"));
}

TEST(CliJob, BundledExamplesAreCurrent) {
  // The shipped table is what its documented command writes, the table machine loads it, and
  // the example job validates (dry run).
  const std::string d = checks::scratchDir("cli_job_assets");
  const std::string assets = std::string(NUOFFSET_SOURCE_DIR) + "/assets";
  auto r = checks::runCli("make-table --machine viper-pro-like --spacing 1 -o " + d + "/t.csv");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(slurp(d + "/t.csv"), slurp(assets + "/tables/viper-pro-like_1in.csv"));
  r = checks::runCli("job --dry-run --machine-check " + assets + "/jobs/demo_platform.json");
  EXPECT_EQ(r.code, 2);  // an unknown flag is a usage error
  r = checks::runCli("job --dry-run " + assets + "/jobs/demo_platform.json -o " + d + "/demo");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_FALSE(fs::exists(d + "/demo"));
  r = checks::runCli("-q compensate " + assets + "/demo/cube_1in.stl --at 14,11.5 --voxel 0.008 " +
                     "--machine viper-pro-like-table -o " + d + "/c.stl --report " + d + "/c.json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(readJson(d + "/c.json")["machine"]["model"], "table");
}

TEST(CliJob, APartThatFailsWhileRunningStopsTheJobWithoutAReport) {
  const std::string d = checks::scratchDir("cli_job_thin");
  writeStl(makeBox({0, 0, 0.002}, {0.5, 0.5, 0.004}), d + "/foil.stl");  // thinner than the bullet
  writeStl(makeBox({0, 0, 0.2}, {0.4, 0.4, 0.4}), d + "/cube.stl");
  std::ofstream(d + "/job.json")
      << R"({"machine": "viper-pro-like", "output": "out", "voxel": 0.005,
      "parts": [{"file": "cube.stl", "at": [0, 0]}, {"file": "foil.stl", "at": [5, 5]}]})";
  const auto r = checks::runCli("--threads 1 job " + d + "/job.json");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("parts[1] ('foil')"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("nothing is left to draw"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d + "/out/job_report.json"));
  EXPECT_FALSE(fs::exists(d + "/out/foil.stl"));
  for (const auto& e : fs::directory_iterator(d + "/out"))  // no temporaries left behind
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
}

TEST(CliJob, APartOverTheBudgetRunsInTilesAndItsStlIsStreamedValid) {
  // The frame at 0.003 in needs about 0.32 GiB whole; under a 0.3 GiB budget the job runs it
  // in tiles, writing its STL tile by tile (ValidStlStream), and stays near the estimate.
  // The plain mesh (adaptivity 0, no sharp features) is the one-tile run's; the default
  // (bounded) mesh keeps the seams' cells, so it is checked for validity and volume.
  const std::string d = checks::scratchDir("cli_job_tiles");
  ASSERT_EQ(checks::shell(std::string(NUOFFSET_CLI) + " -q make-demo " + d), 0);
  std::ofstream(d + "/job.json") << R"({"machine": "viper-pro-like", "output": "out",
      "voxel": 0.003, "adaptivity": 0, "sharp_features": false,
      "parts": [{"file": "frame.stl", "at": [-13, -10]}]})";
  const auto r = checks::runCli("--memory-budget 0.3 job " + d + "/job.json");
  ASSERT_EQ(r.code, 0) << r.err;
  const json rep = readJson(d + "/out/job_report.json");
  const json& part = rep["parts"][0];
  ASSERT_TRUE(part["resolution"]["tiles"].is_object()) << part["resolution"].dump();
  EXPECT_GT(part["resolution"]["tiles"]["count"].get<int>(), 1);
  size_t triangles = 0;
  EXPECT_EQ(checks::stlSlicerDefects(d + "/out/frame.stl", &triangles), "");
  EXPECT_GT(triangles, 100000u);
  EXPECT_FALSE(part["output"]["mesh_defects"]["written"]["boundary_edges"].get<size_t>());
  // The estimate is one tile's run, the stream's window, the .vdb grids and the process,
  // not the whole mesh, and the run stays near it (it took twice the estimate when the
  // estimate left out the process).
  const double estimate = part["memory_bytes"]["estimated_peak"].get<double>();
  EXPECT_LE(estimate, 0.3 * double(1 << 30));
#ifndef __SANITIZE_ADDRESS__  // AddressSanitizer's shadow memory and quarantine are not counted
  EXPECT_LE(part["memory_bytes"]["peak_rss"].get<double>(), 1.15 * estimate);
#endif
  // The tiles' triangles are a forced one-tile run's: the same count and volume.
  const auto one = checks::runCli("-q compensate " + d + "/frame.stl --at -13,-10 --voxel 0.003 " +
                                  "--adaptivity 0 --no-sharp-features --tile-size 100 -o " + d +
                                  "/one.stl --report " + d + "/one.json");
  ASSERT_EQ(one.code, 0) << one.err;
  const json single = readJson(d + "/one.json");
  EXPECT_EQ(part["output"]["triangles"], single["output"]["triangles"]);
  EXPECT_NEAR(part["output"]["volume"].get<double>(), single["output"]["volume"].get<double>(),
              1e-9 * single["output"]["volume"].get<double>());
  std::printf(
      "[job tiles] %d tiles of %d voxels, %zu triangles, estimate %.0f MiB, peak RSS %.0f "
      "MiB\n",
      part["resolution"]["tiles"]["count"].get<int>(),
      part["resolution"]["tiles"]["side_voxels"].get<int>(), triangles, estimate / (1 << 20),
      part["memory_bytes"]["peak_rss"].get<double>() / (1 << 20));
  // The default mesh in the same tiles.
  std::ofstream(d + "/default.json") << R"({"machine": "viper-pro-like", "output": "dflt",
      "voxel": 0.003, "parts": [{"file": "frame.stl", "at": [-13, -10]}]})";
  const auto b = checks::runCli("--memory-budget 0.3 job " + d + "/default.json");
  ASSERT_EQ(b.code, 0) << b.err;
  const json bounded = readJson(d + "/dflt/job_report.json")["parts"][0];
  EXPECT_GT(bounded["resolution"]["tiles"]["count"].get<int>(), 1);
  size_t fewer = 0;
  EXPECT_EQ(checks::stlSlicerDefects(d + "/dflt/frame.stl", &fewer), "");
  EXPECT_LT(fewer, triangles / 5);
  const auto whole =
      checks::runCli("-q compensate " + d + "/frame.stl --at -13,-10 --voxel 0.003 " +
                     "--tile-size 100 -o " + d + "/whole.stl --report " + d + "/whole.json");
  ASSERT_EQ(whole.code, 0) << whole.err;
  const double volume = readJson(d + "/whole.json")["output"]["volume"].get<double>();
  EXPECT_NEAR(bounded["output"]["volume"].get<double>(), volume, 1e-4 * volume);
#ifndef __SANITIZE_ADDRESS__
  EXPECT_LE(bounded["memory_bytes"]["peak_rss"].get<double>(),
            1.15 * bounded["memory_bytes"]["estimated_peak"].get<double>());
#endif
  std::printf("[job tiles] default mesh: %zu triangles (%.1f%%)\n", fewer,
              100.0 * double(fewer) / double(triangles));
}
