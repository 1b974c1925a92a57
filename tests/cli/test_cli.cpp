// The CLI as a user runs it: exit codes, messages, atomic outputs, real and bad parts.
#include <gtest/gtest.h>
#include <unistd.h>

#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Count.h>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "cli/cli_run.h"
#include "helpers/mesh_checks.h"
#include "nuoffset/mesh/primitives.h"
#include "nuoffset/mesh/read_mesh.h"
#include "nuoffset/mesh/write_stl.h"

using namespace nuoffset;
namespace fs = std::filesystem;

namespace {

using checks::CliRun;
CliRun run(const std::string& args) {
  return checks::runCli(args);
}

bool onlyExpectedFiles(const std::string& d, size_t n) {
  size_t count = 0;
  for (const auto& e : fs::directory_iterator(d)) {
    if (e.path().filename().string().find(".tmp.") != std::string::npos) return false;
    ++count;
  }
  return count == n;
}

TEST(Cli, HelpVersionAndUsage) {
  EXPECT_EQ(run("--help").code, 0);
  EXPECT_EQ(run("--version").code, 0);
  EXPECT_EQ(run("").code, 2);
  EXPECT_EQ(run("compensate").code, 2);
  EXPECT_EQ(run("frobnicate x").code, 2);
  EXPECT_EQ(run("compensate a.stl -o b.stl --voxel 0.002 --tolerance 0.002").code, 2);
}

TEST(Cli, CompensatesAPartWithAllOutputs) {
  const std::string d = checks::scratchDir("cli_full");
  writeStl(makeFrame({0, 0, 0.2}, {1.0, 0.8, 0.4}, 0.4), d + "/part.stl");
  // In mm and placed: the outputs come back in mm.
  TriangleMesh mm = makeFrame({0, 0, 0}, {25.4, 20.32, 10.16}, 10.16);
  writeStl(mm, d + "/part_mm.stl");
  const CliRun r =
      run("-q compensate " + d + "/part_mm.stl --units mm --at 12,9 --voxel 0.003 -o " + d +
          "/tp.stl --vdb " + d + "/tp.vdb --report " + d + "/r.json");
  ASSERT_EQ(r.code, 0) << r.err;
  const TriangleMesh tp = readMesh(d + "/tp.stl");
  EXPECT_EQ(checks::watertightOutward(tp), "");
  const Box3 b = tp.bounds();
  EXPECT_NEAR(b.max.z, 10.16, 0.01);          // top unchanged, in mm
  EXPECT_NEAR(b.center().x, 12 * 25.4, 0.2);  // platform position, in mm
  std::ifstream in(d + "/r.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["machine"]["name"], "viper-pro-like");
  EXPECT_GT(j["voxels"]["part_active"].get<double>(), 1e5);
  EXPECT_GT(j["beam_angle_degrees"]["max"].get<double>(), 20);
  const double down = j["offset_distance"]["down_facing"]["mean"],
               walls = j["offset_distance"]["walls"]["mean"];
  EXPECT_NEAR(down, 0.0134, 0.0005);  // inches: the tilted bullet's depth at (12, 9)
  EXPECT_NEAR(walls, 0.0059, 0.0005);
  EXPECT_LT(std::fabs(j["offset_distance"]["up_facing"]["mean"].get<double>()), 0.0002);
  EXPECT_TRUE(j["timings_seconds"].contains("erode"));
  EXPECT_GT(j["memory_bytes"]["peak_rss"].get<double>(), 0);
  // The .vdb reads back with the three named grids, their classes and metadata, in mm.
  openvdb::initialize();
  openvdb::io::File file(d + "/tp.vdb");
  file.open();
  std::set<std::string> names;
  for (auto it = file.beginName(); it != file.endName(); ++it) names.insert(*it);
  EXPECT_EQ(names, (std::set<std::string>{"part", "toolpath", "compensation"}));
  const auto toolpath = openvdb::gridPtrCast<openvdb::FloatGrid>(file.readGrid("toolpath"));
  const auto part = openvdb::gridPtrCast<openvdb::FloatGrid>(file.readGrid("part"));
  const auto comp = openvdb::gridPtrCast<openvdb::FloatGrid>(file.readGrid("compensation"));
  file.close();
  ASSERT_TRUE(toolpath && part && comp);
  EXPECT_EQ(toolpath->getGridClass(), openvdb::GRID_LEVEL_SET);
  EXPECT_EQ(part->getGridClass(), openvdb::GRID_LEVEL_SET);
  EXPECT_EQ(toolpath->metaValue<std::string>("units"), "mm");
  EXPECT_EQ(toolpath->metaValue<std::string>("machine"), "viper-pro-like");
  EXPECT_NEAR(std::stod(toolpath->metaValue<std::string>("voxel_size")), 0.003 * 25.4, 1e-6);
  EXPECT_NEAR(toolpath->voxelSize()[0], 0.003 * 25.4, 1e-9);
  EXPECT_NEAR(std::stod(toolpath->metaValue<std::string>("cure_depth")), 0.015 * 25.4, 1e-6);
  // Compensation values are offsets in mm: between 0 (top) and about the cure depth.
  const auto range = openvdb::tools::minMax(comp->tree());
  EXPECT_GE(range.min(), 0.0f);
  EXPECT_LE(range.max(), 0.015f * 25.4f * 1.01f);
  EXPECT_TRUE(onlyExpectedFiles(d, 5));
}

TEST(Cli, BadInputsExitTwoAndWriteNothing) {
  const std::string d = checks::scratchDir("cli_bad");
  writeStl(makeBox({0, 0, 0.5}, {1, 1, 1}), d + "/cube.stl");
  TriangleMesh open = makeBox({0, 0, 0.5}, {1, 1, 1});
  open.triangles.pop_back();
  writeStl(open, d + "/open.stl");
  const std::string out = " -o " + d + "/out.stl";
  struct Case {
    std::string args, needle;
    int code;
  };
  const Case cases[] = {
      {"compensate " + d + "/missing.stl" + out, "missing.stl: no such file", 2},
      {"compensate " + d + "/open.stl" + out, "3 boundary edges in 1 hole", 2},
      {"compensate " + d + "/cube.stl -o " + d + "/nofolder/out.stl", "does not exist", 2},
      {"compensate " + d + "/cube.stl -o " + d + "/cube.stl", "overwrite the input", 2},
      {"compensate " + d + "/cube.stl --at 100,0" + out, "leaves the platform", 2},
      {"compensate " + d + "/cube.stl --units mm --at 0,0 --voxel 0.001" + out, "", 0},
      {"compensate " + d + "/cube.stl --beam-radius 0" + out, "beam_radius", 2},
      {"compensate " + d + "/cube.stl --cure-depth -1" + out, "cure_depth", 2},
      {"compensate " + d + "/cube.stl --mirror-height -5" + out, "mirror", 2},
      {"compensate " + d + "/cube.stl --machine nope" + out, "unknown machine", 2},
      // A voxel or tolerance that is not a positive length was once taken as "not given".
      {"compensate " + d + "/cube.stl --voxel -1" + out, "--voxel", 2},
      {"compensate " + d + "/cube.stl --voxel 0" + out, "--voxel", 2},
      {"compensate " + d + "/cube.stl --tolerance -0.001" + out, "--tolerance", 2},
      {"compensate " + d + "/cube.stl --voxel 0.00002 --memory-budget 1" + out, "GiB", 3},
  };
  for (const Case& c : cases) {
    fs::remove(d + "/out.stl");
    const CliRun r = run(c.args);
    EXPECT_EQ(r.code, c.code) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.needle), std::string::npos) << c.args << "\n" << r.err;
    if (c.code != 0) {
      EXPECT_FALSE(fs::exists(d + "/out.stl")) << c.args;
    }
  }
  for (const auto& e : fs::directory_iterator(d))
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << e.path();
}

TEST(Cli, SharedRealPartsRunAndBadOnesAreRefused) {
  const std::string models = checks::sharedModels();
  if (models.empty()) GTEST_SKIP() << "../shared/models is absent; skipping real parts";
  const std::string d = checks::scratchDir("cli_real");
  for (const auto& e : fs::directory_iterator(models + "/parts")) {
    if (e.path().extension() != ".stl") continue;
    // Scale to about 2 in: rescale the file into inches first.
    TriangleMesh m = readMesh(e.path().string());
    const Vec3 size = m.bounds().size();
    m.scale(2.0 / std::max({size.x, size.y, size.z}));
    const std::string in = d + "/" + e.path().filename().string();
    writeStl(m, in);
    const CliRun r =
        run("-q compensate " + in + " --units in --at 6,-4 --voxel 0.004 -o " + d + "/tp.stl");
    EXPECT_EQ(r.code, 0) << e.path() << "\n" << r.err;
    if (r.code == 0) {
      // What a slicer checks, read independently of the library: closed, manifold (edges and
      // vertices), oriented, no zero-area triangle; and outward.
      size_t n = 0;
      EXPECT_EQ(checks::stlSlicerDefects(d + "/tp.stl", &n), "") << e.path();
      EXPECT_GT(readMesh(d + "/tp.stl").signedVolume(), 0) << e.path();
      std::printf("%-45s %8zu triangles, valid\n", e.path().filename().c_str(), n);
    }
  }
  for (const char* bad : {"hourglass_missing_facet.stl", "stanford_bunny_open_scan.stl",
                          "openscad_nonmanifold_edges.stl", "triangle_soup_100.stl"}) {
    const CliRun r = run("compensate " + models + "/bad/" + bad + " --at 0,0 -o " + d + "/bad.stl");
    EXPECT_EQ(r.code, 2) << bad << "\n" << r.err;
    EXPECT_NE(r.err.find(bad), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(d + "/bad.stl"));
  }
}

TEST(Cli, RealPartsAtTheirOwnSizeGiveValidToolpaths) {
  // At its own size (mm) thingi10k_99865 gave 8 non-manifold edges, 21 misoriented edges
  // and 10 zero-area triangles before the writer repaired the mesher's output; the other
  // parts at their own size on the same corner of the platform.
  const std::string models = checks::sharedModels();
  if (models.empty()) GTEST_SKIP() << "../shared/models is absent; skipping real parts";
  const std::string d = checks::scratchDir("cli_real_size");
  struct Case {
    const char* file;
    const char* flags;
  };
  for (const Case& c :
       {Case{"thingi10k_99865.stl", "--units mm --at -12,-10 --voxel 0.005"},
        Case{"thingi10k_99865.stl", "--units mm --at 10,8 --rotate 30 --voxel 0.004"},
        Case{"prusa_M3x10_screw.stl", "--units mm --at 13,-11 --voxel 0.002"},
        // Wrote 5 zero-area triangles (tiny triangles and a needle, edges down to 1e-7 mm)
        // when the repair only split caps' neighbours, each split making a new needle.
        Case{"3dbenchy_gunwale.stl", "--units mm --at 9,2 --voxel 0.002"},
        Case{"xyz_calibration_cube_20mm.stl", "--units mm --at -13,11 --rotate 17 --voxel 0.004"},
        // The opt-in mesher: sharp features and the bounded adaptive mesh.
        Case{"thingi10k_99865.stl",
             "--units mm --at -12,-10 --voxel 0.005 --sharp-features --max-deviation 0.0005"},
        Case{"xyz_calibration_cube_20mm.stl",
             "--units mm --at -13,11 --rotate 17 --voxel 0.004 --sharp-features "
             "--max-deviation 0.0004"},
        // Refused with 10 and 12 crossing pairs while merged regions' polygons went unchecked
        // (untangling looks only near large moves); their cells are now meshed again unmerged.
        Case{"prusa_extruder_idler.stl",
             "--units mm --at 5,-5 --voxel 0.005 --max-deviation 0.0005"},
        Case{"prusa_extruder_idler.stl",
             "--units mm --at 5,-5 --voxel 0.005 --sharp-features --max-deviation 0.0005"},
        // Refused with 2 crossing pairs while untangling tested the points in double: the
        // float file's rounding made them cross (and the check read x and y unrounded).
        Case{"menger_sponge_level3.stl", "--units in --at 10,-5 --voxel 0.006 --sharp-features"},
        // Refused with 31 crossing pairs while seam strips kept quadratic-error vertices
        // that untangling could not move (pinned); the strips are now meshed plain.
        Case{"menger_sponge_level3.stl",
             "--units in --at 10,-5 --voxel 0.006 --sharp-features --tile-size 0.5"}}) {
    const std::string out = d + "/tp.stl", rep = d + "/tp.json";
    const CliRun r = run(std::string("-q compensate ") + models + "/parts/" + c.file + " " +
                         c.flags + " -o " + out + " --report " + rep);
    ASSERT_EQ(r.code, 0) << c.file << " " << c.flags << "\n" << r.err;
    size_t n = 0;
    EXPECT_EQ(checks::stlSlicerDefects(out, &n), "") << c.file << " " << c.flags;
    std::ifstream in(rep);
    const nlohmann::json j = nlohmann::json::parse(in);
    EXPECT_TRUE(j["output"]["written"].get<bool>()) << c.file << " " << c.flags;
    EXPECT_TRUE(j["output"]["refused"].is_null()) << c.file << " " << c.flags;
    const auto& before = j["output"]["mesh_defects"]["before_repair"];
    const auto& written = j["output"]["mesh_defects"]["written"];
    for (const char* k : {"boundary_edges", "non_manifold_edges", "misoriented_edges",
                          "non_manifold_vertices", "zero_area_triangles"})
      EXPECT_EQ(written[k].get<size_t>(), 0u) << c.file << " " << k;
    // And no crossing triangles: the mesh is untangled before it is written (the library's
    // count, checked against constructed crossings in ValidateMesh.*).
    EXPECT_EQ(written["self_intersections"].get<size_t>(), 0u) << c.file << " " << c.flags;
    std::printf(
        "%-32s %-50s %8zu triangles; before repair: %s; self-intersecting pairs "
        "written: %s\n",
        c.file, c.flags, n, before.dump().c_str(), written["self_intersections"].dump().c_str());
  }
}

TEST(Cli, TwoInchPartsTheBoundedMesherRefusedAreWritten) {
  // The stress bench's parts at 2 in, 0.005 in, --sharp-features --max-deviation a tenth of a
  // voxel, where the writer refused the toolpath (2026-12-24): fandisk at the -x edge turned
  // 30 degrees (a crossing pair at the mesher's own points: its quad's other diagonal now),
  // and the calibration cube at the centre, 0 and 30 degrees (zero-area caps whose neighbours
  // were slivers on a concave edge's line: exit 1 at 89fbaa6 with 3 and 13 zero-area
  // triangles and 16 and 96 boundary edges left).
  const std::string models = checks::sharedModels();
  if (models.empty()) GTEST_SKIP() << "../shared/models is absent; skipping real parts";
  const std::string d = checks::scratchDir("cli_two_inch_bounded");
  struct Case {
    const char* part;
    const char* flags;
    bool flips;
  };
  for (const Case& c : {Case{"fandisk", "--at -13,0 --rotate 30", true},
                        Case{"xyz_calibration_cube_20mm", "--at 0,0", false},
                        Case{"xyz_calibration_cube_20mm", "--at 0,0 --rotate 30", false}}) {
    TriangleMesh m = readMesh(models + "/parts/" + c.part + ".stl");
    const Vec3 size = m.bounds().size();
    m.scale(2.0 / std::max({size.x, size.y, size.z}));
    const std::string in = d + "/" + c.part + ".stl", out = d + "/tp.stl", rep = d + "/tp.json";
    writeStl(m, in);
    const CliRun r = run("-q compensate " + in + " --units in " + c.flags +
                         " --voxel 0.005 --sharp-features --max-deviation 0.0005 -o " + out +
                         " --report " + rep);
    ASSERT_EQ(r.code, 0) << c.part << " " << c.flags << "\n" << r.err;
    size_t n = 0;
    EXPECT_EQ(checks::stlSlicerDefects(out, &n), "") << c.part << " " << c.flags;
    std::ifstream is(rep);
    const nlohmann::json j = nlohmann::json::parse(is);
    EXPECT_EQ(j["output"]["mesh_defects"]["written"]["self_intersections"].get<size_t>(), 0u);
    if (c.flips) {
      EXPECT_GE(j["output"]["mesh"]["quads_flipped"].get<size_t>(), 1u);
    }
    std::printf("%-26s %-24s %8zu triangles written; before repair: %s; quads flipped %s\n", c.part,
                c.flags, n, j["output"]["mesh_defects"]["before_repair"].dump().c_str(),
                j["output"]["mesh"]["quads_flipped"].dump().c_str());
  }
}

TEST(Cli, CrossingsUntangledInTheLastMeshingStillLetItSplitWhatIsBeyond) {
  // fertility at its own size, whole, at 0.004 in: its last meshing keeps 2 crossing
  // triangles for the in-place untangling, and they kept the split from running, so chords of
  // merged cells were written 0.1415 voxel from the zero set (2026-12-25). The split now runs
  // after the untangling (0.1081, the rest at sharp features), and the simplification still
  // keeps its result: 533,570 triangles before, 533,896 now.
  const std::string models = checks::sharedModels();
  if (models.empty()) GTEST_SKIP() << "../shared/models is absent; skipping real parts";
  const std::string d = checks::scratchDir("cli_split_after_untangling");
  const std::string out = d + "/tp.stl", rep = d + "/tp.json";
  const CliRun r = run("-q compensate " + models +
                       "/parts/fertility_genus4.stl --units mm --at -1,8.5 --voxel 0.004 -o " +
                       out + " --report " + rep);
  ASSERT_EQ(r.code, 0) << r.err;
  size_t n = 0;
  EXPECT_EQ(checks::stlSlicerDefects(out, &n), "");
  std::ifstream is(rep);
  const nlohmann::json j = nlohmann::json::parse(is);
  const auto& mesh = j["output"]["mesh"];
  EXPECT_GT(mesh["crossing_triangles_as_written"].get<size_t>(), 0u) << "the case it guards";
  EXPECT_GT(mesh["edges_split_to_the_bound"].get<size_t>(), 0u);
  EXPECT_TRUE(mesh["simplification"]["kept"].get<bool>());
  const double deviation = j["output"]["deviation"]["max_voxels"].get<double>();
  EXPECT_LT(deviation, 0.12);
  EXPECT_LT(n, 600000u);
  EXPECT_EQ(j["output"]["mesh_defects"]["written"]["self_intersections"].get<size_t>(), 0u);
  std::printf(
      "fertility, 0.004 in, whole: %zu triangles within %.4f voxel; %zu edges split, "
      "%zu triangles crossed as written\n",
      n, deviation, mesh["edges_split_to_the_bound"].get<size_t>(),
      mesh["crossing_triangles_as_written"].get<size_t>());
}

/// Sets an environment variable for the CLI runs of a scope (each test is its own process).
struct ScopedEnv {
  const char* name;
  ScopedEnv(const char* n, const char* value) : name(n) { ::setenv(n, value, 1); }
  ~ScopedEnv() { ::unsetenv(name); }
};

TEST(Cli, ARefusedToolpathIsNotWrittenAndItsReportSaysWhy) {
  // The Menger sponge at its size with --sharp-features at 0.006 in: its quadratic-error
  // vertices fold the mesh (908 crossing pairs before untangling). With untangling off (the
  // test hook) the writer finds the crossings (706 pairs) and refuses the toolpath. (No real
  // run is refused today: in 0.5 in tiles it kept 31 pairs at pinned seam vertices until the
  // seam strips were meshed plain.)
  const std::string models = checks::sharedModels();
  if (models.empty()) GTEST_SKIP() << "../shared/models is absent; skipping real parts";
  const ScopedEnv noUntangling("NUOFFSET_TEST_UNTANGLE_PASSES", "0");
  const std::string d = checks::scratchDir("cli_refused");
  const std::string part = models + "/parts/menger_sponge_level3.stl";
  const std::string flags = " --units in --at 10,-5 --voxel 0.006 --sharp-features";
  const std::string out = d + "/tp.stl", rep = d + "/tp.json";
  const CliRun r = run("-q compensate " + part + flags + " -o " + out + " --report " + rep +
                       " --vdb " + d + "/tp.vdb --layers " + d + "/tp.cli --layer-thickness 0.004");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find(out + ": not written"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("self-intersecting triangle pair"), std::string::npos) << r.err;
  // Only the report: no toolpath, .vdb, layers or temporary.
  EXPECT_TRUE(onlyExpectedFiles(d, 1));
  ASSERT_TRUE(fs::exists(rep));
  std::ifstream in(rep);
  const nlohmann::json j = nlohmann::json::parse(in);
  const auto& o = j["output"];
  EXPECT_FALSE(o["written"].get<bool>());
  ASSERT_TRUE(o["refused"].is_string());
  EXPECT_NE(r.err.find(o["refused"].get<std::string>()), std::string::npos);
  const size_t left = o["mesh_defects"]["written"]["self_intersections"].get<size_t>();
  EXPECT_GT(left, 0u);
  EXPECT_NE(o["refused"].get<std::string>().find(std::to_string(left) + " self-intersecting"),
            std::string::npos);
  EXPECT_TRUE(j["layers"].is_null());
  std::printf("refused: %zu crossing pairs left, report written\n", left);
  // Without --report nothing at all is written.
  for (auto& e : fs::directory_iterator(d)) fs::remove_all(e.path());
  EXPECT_EQ(run("-q compensate " + part + flags + " -o " + out).code, 1);
  EXPECT_TRUE(onlyExpectedFiles(d, 0));
}

}  // namespace

namespace {

TEST(Cli, BoundedAdaptiveMeshWithSharpFeatures) {
  // The default mesh (sharp features, the bound a tenth of a voxel, simplified) against the
  // plain one (--adaptivity 0 --no-sharp-features): fewer triangles, the bound and what the
  // mesher did in the report, a valid file, the same bytes as the flags given explicitly;
  // bad values and conflicting flags are refused with nothing written.
  const std::string d = checks::scratchDir("cli_bounded");
  writeStl(makeBox({0, 0, 0.25}, {0.5, 0.5, 0.5}, 17), d + "/box.stl");
  const std::string base = "-q compensate " + d + "/box.stl --at 13,10 --voxel 0.004 ";
  const CliRun plain = run(base + "--adaptivity 0 --no-sharp-features -o " + d +
                           "/plain.stl --report " + d + "/plain.json");
  ASSERT_EQ(plain.code, 0) << plain.err;
  const CliRun bounded = run(base + "-o " + d + "/bounded.stl --report " + d + "/bounded.json");
  ASSERT_EQ(bounded.code, 0) << bounded.err;
  const CliRun given = run(base + "--sharp-features --max-deviation 0.0004 -o " + d + "/given.stl");
  ASSERT_EQ(given.code, 0) << given.err;
  EXPECT_TRUE(checks::slurp(d + "/given.stl") == checks::slurp(d + "/bounded.stl"));
  std::ifstream pin(d + "/plain.json"), bin(d + "/bounded.json");
  const nlohmann::json p = nlohmann::json::parse(pin), b = nlohmann::json::parse(bin);
  const size_t tp = p["output"]["triangles"], tb = b["output"]["triangles"];
  std::printf("box 0.5 in at 0.004 in: %zu triangles plain, %zu bounded (%.1f%%); mesh %s\n", tp,
              tb, 100.0 * double(tb) / double(tp), b["output"]["mesh"].dump().c_str());
  EXPECT_LT(tb, tp / 50);  // 1.1% measured (11% before the simplification): edges remain
  // The simplification, as the report states it; --no-mesh-simplify writes the mesher's mesh.
  const nlohmann::json& simple = b["output"]["mesh"]["simplification"];
  EXPECT_TRUE(simple["kept"].get<bool>()) << simple.dump();
  EXPECT_GT(simple["triangles_before"].get<size_t>(), 5 * tb);  // 10x measured
  EXPECT_TRUE(p["output"]["mesh"]["simplification"].is_null());
  EXPECT_LE(b["output"]["deviation"]["max"].get<double>(), 0.0004);
  const CliRun unsimplified =
      run(base + "--sharp-features --max-deviation 0.0004 --no-mesh-simplify -o " + d +
          "/unsimplified.stl --report " + d + "/unsimplified.json");
  ASSERT_EQ(unsimplified.code, 0) << unsimplified.err;
  std::ifstream uin(d + "/unsimplified.json");
  const nlohmann::json u = nlohmann::json::parse(uin);
  EXPECT_EQ(u["output"]["triangles"], simple["triangles_before"]);
  EXPECT_TRUE(u["output"]["mesh"]["simplification"].is_null());
  EXPECT_NEAR(u["output"]["volume"].get<double>(), b["output"]["volume"].get<double>(),
              1e-4 * b["output"]["volume"].get<double>());
  EXPECT_DOUBLE_EQ(b["resolution"]["max_deviation"].get<double>(), 0.0004);
  EXPECT_TRUE(p["resolution"]["max_deviation"].is_null());
  EXPECT_GT(b["output"]["mesh"]["sharp_vertices"].get<size_t>(), 100u);
  EXPECT_EQ(p["output"]["mesh"]["sharp_vertices"].get<size_t>(), 0u);
  EXPECT_TRUE(b["output"]["deviation"]["sharp_features"]["samples"].get<size_t>() > 0);
  size_t n = 0;
  EXPECT_EQ(checks::stlSlicerDefects(d + "/bounded.stl", &n), "");
  EXPECT_EQ(n, tb);
  for (const char* bad :
       {"--max-deviation -0.001", "--max-deviation 0", "--max-deviation 0.0004 --adaptivity 0.1",
        "--adaptivity 2", "--no-mesh-simplify --adaptivity 0"}) {
    const CliRun r = run(base + bad + " -o " + d + "/bad.stl");
    EXPECT_EQ(r.code, 2) << bad << "\n" << r.err;
    EXPECT_NE(r.err.find(std::string(bad).substr(0, 12)), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(d + "/bad.stl")) << bad;
  }
}

}  // namespace
