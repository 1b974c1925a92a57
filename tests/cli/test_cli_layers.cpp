// Layer files as a user writes them: SLC from compensate and one per part from a job, hatched
// CLI with borders and SVG previews, the report's path lengths, and bad hatch values refused
// before any work.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>

#include "cli/cli_run.h"
#include "helpers/mesh_checks.h"
#include "nuoffset/layers/cli_file.h"
#include "nuoffset/layers/slc_file.h"

using namespace nuoffset;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using checks::demoFolder;
using checks::filesIn;
using checks::slurp;

}  // namespace

TEST(CliLayerFiles, CompensateWritesSlcAndHatchedCliThatAgree) {
  const std::string d = demoFolder("cli_layers_compensate");
  fs::create_directories(d + "/svg");
  const std::string common = "-q compensate " + d + "/frame.stl --at -13,-10 --voxel 0.005 ";
  auto r = checks::runCli(common + "-o " + d + "/a.stl --layers " + d +
                          "/a.slc --layer-thickness 0.005");
  ASSERT_EQ(r.code, 0) << r.err;
  r = checks::runCli(common + "-o " + d + "/b.stl --layers " + d +
                     "/b.cli --layer-thickness 0.005 --cli-format binary --hatch-spacing 0.006 "
                     "--hatch-angle 15 --borders 1 --svg " +
                     d + "/svg --report " + d + "/b.json");
  ASSERT_EQ(r.code, 0) << r.err;
  const SlcFile slc = readSlcFile(d + "/a.slc");
  const LayerFile cli = readCliFile(d + "/b.cli");
  ASSERT_GT(slc.layers.size(), 50u);
  ASSERT_EQ(cli.layers.size(), slc.layers.size());
  EXPECT_EQ(slc.unit, Unit::Inch);
  EXPECT_EQ(slc.sampling.at(0).lineWidthCompensation, 0);
  size_t hatches = 0;
  for (size_t i = 0; i < slc.layers.size(); ++i) {
    // SLC holds the contours; the CLI file the same contours (float32 both), then the two
    // borders (outer and hole) as polylines, then the hatches.
    const Layer &s = slc.layers[i], &c = cli.layers[i];
    ASSERT_EQ(s.contours.size(), 2u);
    ASSERT_EQ(c.contours.size(), 4u) << "two contours and two borders";
    EXPECT_EQ(float(s.z), float(c.z));
    for (size_t k = 0; k < 2; ++k) {
      ASSERT_EQ(s.contours[k].points.size(), c.contours[k].points.size());
      for (size_t p = 0; p < s.contours[k].points.size(); ++p) {
        EXPECT_EQ(float(s.contours[k].points[p].x), float(c.contours[k].points[p].x));
        EXPECT_EQ(float(s.contours[k].points[p].y), float(c.contours[k].points[p].y));
      }
    }
    EXPECT_FALSE(c.hatches.empty()) << "z " << c.z;
    hatches += c.hatches.size();
  }
  EXPECT_GT(hatches, 1000u);
  const json rep = json::parse(slurp(d + "/b.json"));
  const json& L = rep.at("layers");
  EXPECT_EQ(L.at("format"), "cli-binary");
  EXPECT_EQ(L.at("count").get<size_t>(), cli.layers.size());
  EXPECT_EQ(L.at("hatches").get<size_t>(), hatches);
  EXPECT_DOUBLE_EQ(L.at("hatch").at("spacing").get<double>(), 0.006);
  EXPECT_EQ(L.at("hatch").at("borders").get<int>(), 1);
  EXPECT_GT(L.at("marked_length").get<double>(), L.at("jump_length").get<double>());
  EXPECT_GT(L.at("jump_length").get<double>(), 0);
  EXPECT_LE(L.at("max_layers_held").get<size_t>(), 64u);
  std::printf("frame: %zu layers, %zu hatches, marked %.1f in, jumps %.1f in\n", cli.layers.size(),
              hatches, L.at("marked_length").get<double>(), L.at("jump_length").get<double>());
  EXPECT_EQ(filesIn(d + "/svg"), cli.layers.size());
  const std::string svg = slurp(d + "/svg/layer_00010.svg");
  EXPECT_NE(svg.find("green: hatch"), std::string::npos);
  EXPECT_NE(svg.find("grey: target part"), std::string::npos);
}

TEST(CliLayerFiles, JobWritesOneSlcPerPartAndAHatchedPlatformCli) {
  const std::string d = demoFolder("cli_layers_job");
  const json parts = json::array({{{"file", "cube_1in.stl"}, {"at", {-12, -9}}, {"name", "a"}},
                                  {{"file", "frame.stl"}, {"at", {12, 9}}, {"name", "b"}}});
  json job = {{"machine", "viper-pro-like"},
              {"output", "out"},
              {"voxel", 0.01},
              {"vdb", false},
              {"layers", {{"file", "platform.slc"}, {"thickness", 0.01}}},
              {"parts", parts}};
  std::ofstream(d + "/job.json") << job.dump(2);
  auto r = checks::runCli("-q job " + d + "/job.json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_FALSE(fs::exists(d + "/out/platform.slc")) << "SLC has no part labels: one per part";
  const SlcFile a = readSlcFile(d + "/out/platform_a.slc"),
                b = readSlcFile(d + "/out/platform_b.slc");
  EXPECT_GT(a.layers.size(), 50u);
  EXPECT_GT(b.layers.size(), 20u);
  for (const Layer& L : b.layers) EXPECT_EQ(L.contours.size(), 2u);
  const json rep = json::parse(slurp(d + "/out/job_report.json"));
  EXPECT_EQ(rep["layers"]["files"].size(), 2u);
  EXPECT_EQ(rep["parts"][1]["layers"]["file"], d + "/out/platform_b.slc");
  EXPECT_EQ(rep["parts"][1]["layers"]["count"].get<size_t>(), b.layers.size());

  // The same platform hatched into one CLI file from the job file's own settings.
  job["output"] = "out2";
  job["layers"] = {{"file", "platform.cli"},
                   {"thickness", 0.01},
                   {"hatch", {{"spacing", 0.01}, {"rotation", 90}}}};
  std::ofstream(d + "/job2.json") << job.dump(2);
  r = checks::runCli("-q job " + d + "/job2.json");
  ASSERT_EQ(r.code, 0) << r.err;
  const LayerFile cli = readCliFile(d + "/out2/platform.cli");
  ASSERT_EQ(cli.layers.size(), a.layers.size());
  size_t withBoth = 0;
  for (size_t i = 0; i < cli.layers.size(); ++i) {
    bool part[3] = {false, false, false};
    for (const Hatch& h : cli.layers[i].hatches) part[h.part] = true;
    EXPECT_TRUE(part[1]) << "z " << cli.layers[i].z;
    withBoth += part[1] && part[2];
    if (i + 1 < cli.layers.size() && !cli.layers[i].hatches.empty() &&
        !cli.layers[i + 1].hatches.empty()) {
      const Hatch &h0 = cli.layers[i].hatches[0], &h1 = cli.layers[i + 1].hatches[0];
      const double dot = (h0.end.x - h0.start.x) * (h1.end.x - h1.start.x) +
                         (h0.end.y - h0.start.y) * (h1.end.y - h1.start.y);
      EXPECT_NEAR(dot, 0, 1e-6) << "R = 90 degrees turns every layer square";
    }
  }
  EXPECT_EQ(withBoth, b.layers.size());
  EXPECT_EQ(fs::exists(d + "/out2/platform_a.slc"), false);
  size_t temporaries = 0;
  for (auto& e : fs::directory_iterator(d + "/out2"))
    temporaries += e.path().filename().string().find(".tmp.") != std::string::npos;
  EXPECT_EQ(temporaries, 0u) << "spools and geometry temporaries are gone";
}

TEST(CliLayerFiles, BadHatchValuesAreRefusedBeforeAnyWork) {
  const std::string d = demoFolder("cli_layers_bad");
  fs::create_directories(d + "/o");
  const std::string common = "compensate " + d + "/frame.stl --at 10,8 --voxel 0.005 -o " + d +
                             "/o/t.stl --layers " + d + "/o/t.cli --layer-thickness 0.005 ";
  const struct {
    const char* flags;
    const char* says;
  } cases[] = {
      {"--hatch-spacing -0.004", "--hatch-spacing must be a positive length"},
      {"--hatch-spacing nan", "--hatch-spacing"},
      {"--borders 2", "--borders needs --hatch-spacing"},
      {"--hatch-spacing 0.004 --borders -1", "--borders must be in [0, 1000]"},
      {"--hatch-spacing 0.004 --borders 2 --border-spacing -1", "--border-spacing"},
      {"--hatch-spacing 0.004 --borders 60 --border-spacing 0.01", "would consume every section"},
      {"--hatch-spacing 0.004 --hatch-rotation inf", "--hatch-rotation"},
      {"--hatch-spacing 0.004 --layer-format slc", "SLC files carry boundaries only"},
  };
  for (const auto& c : cases) {
    const auto r = checks::runCli(common + c.flags);
    EXPECT_EQ(r.code, 2) << c.flags << ": " << r.err;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << c.flags << ": " << r.err;
    EXPECT_EQ(filesIn(d + "/o"), 0u) << c.flags << ": nothing is written";
  }
  const auto r =
      checks::runCli("compensate " + d + "/frame.stl -o " + d + "/o/t.stl --hatch-spacing 0.004");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--hatch-spacing needs --layers"), std::string::npos) << r.err;
  // A job file's hatch values are refused with their JSON path.
  const json job = {{"machine", "viper-pro-like"},
                    {"output", "o"},
                    {"layers", {{"file", "p.cli"}, {"hatch", {{"spacing", -1}}}}},
                    {"parts", json::array({{{"file", "frame.stl"}, {"at", {0, 0}}}})}};
  std::ofstream(d + "/job.json") << job.dump();
  const auto j = checks::runCli("job " + d + "/job.json");
  EXPECT_EQ(j.code, 2);
  EXPECT_NE(j.err.find("layers.hatch.spacing"), std::string::npos) << j.err;
  EXPECT_EQ(filesIn(d + "/o"), 0u);
}
