// Job files: every bad job names the JSON path of its problem; the memory-budget scheduler.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "helpers/mesh_checks.h"
#include "nuoffset/errors.h"
#include "nuoffset/job/job_file.h"
#include "nuoffset/job/schedule.h"

using namespace nuoffset;

namespace {

/// A folder with a job's part files (parseJob checks only that they exist).
std::string jobFolder() {
  static const std::string dir = [] {
    const std::string d = checks::scratchDir("job_file_" + std::to_string(::getpid()));
    for (const char* n : {"a.stl", "b.stl"}) std::ofstream(d + "/" + n) << "solid x\nendsolid x\n";
    return d;
  }();
  return dir;
}

JobSpec parse(const std::string& json) {
  return parseJob(json, jobFolder() + "/job.json");
}

std::string refusal(const std::string& json) {
  try {
    parse(json);
  } catch (const BadInput& e) {
    return e.what();
  }
  ADD_FAILURE() << "accepted: " << json;
  return "";
}

}  // namespace

TEST(JobFile, AValidJobResolvesPathsAndNames) {
  const JobSpec s = parse(R"({
    "machine": {"profile": "viper-pro-like", "cure_depth": 0.016},
    "output": "out", "units": "mm", "voxel": 0.003,
    "layers": {"file": "out/p.cli", "thickness": 0.004, "format": "binary"},
    "parts": [{"file": "a.stl", "at": [10, 8], "rotate": 30, "lift": 0.1},
              {"file": "a.stl", "at": [-10, 8], "units": "in", "tolerance": 0.001},
              {"file": "b.stl", "name": "bracket-7"}]})");
  EXPECT_EQ(s.machine.name, "viper-pro-like");
  EXPECT_DOUBLE_EQ(s.machine.cureDepth, 0.016);
  EXPECT_EQ(s.outputDir, jobFolder() + "/out");
  ASSERT_EQ(s.parts.size(), 3u);
  EXPECT_EQ(s.parts[0].file, jobFolder() + "/a.stl");
  EXPECT_EQ(s.parts[0].name, "a_1");  // the same file twice: numbered by position
  EXPECT_EQ(s.parts[1].name, "a_2");
  EXPECT_EQ(s.parts[2].name, "bracket-7");
  EXPECT_DOUBLE_EQ((*s.parts[0].placement.at)[0], 10);
  EXPECT_DOUBLE_EQ(s.parts[0].placement.rotateDegrees, 30);
  EXPECT_DOUBLE_EQ(s.parts[0].placement.lift, 0.1);
  EXPECT_EQ(s.meshUnit(s.parts[0]), Unit::Millimetre);
  EXPECT_EQ(s.meshUnit(s.parts[1]), Unit::Inch);
  EXPECT_FALSE(s.parts[2].placement.at.has_value());
  ASSERT_TRUE(s.layers.has_value());
  EXPECT_EQ(s.layers->format, "binary");
  EXPECT_EQ(s.layersPath(), jobFolder() + "/out/out/p.cli");  // relative: inside "output"
}

TEST(JobFile, BadJobsNameTheJsonPath) {
  const std::string ok = R"("machine": "viper-pro-like", "output": "out")";
  auto job = [&](const std::string& parts) { return "{" + ok + ", \"parts\": " + parts + "}"; };
  struct Case {
    std::string json, expect;
  };
  const Case cases[] = {
      {"{", "not valid JSON"},
      {"[]", "must be a JSON object"},
      {R"({"output": "out", "parts": []})", "missing 'machine'"},
      {R"({"machine": "viper-pro-like", "parts": [{"file": "a.stl"}]})", "missing 'output'"},
      {"{" + ok + "}", "missing 'parts'"},
      {job("[]"), "parts: must be a non-empty list"},
      {job(R"([{"file": "a.stl"}])").replace(1, 0, R"("colour": 1, )"), "colour: unknown key"},
      {job(R"([{"file": "a.stl"}, {"file": "a.stl", "rotat": 3}])"), "parts[1].rotat: unknown key"},
      {job(R"([{"file": "missing.stl"}])"), "parts[0].file: '"},
      {job(R"([{"file": 7}])"), "parts[0].file: must be a non-empty string"},
      {job(R"([{"name": "x"}])"), "parts[0]: missing 'file'"},
      {job(R"([{"file": "a.stl", "at": [1]}])"), "parts[0].at: must be [x, y]"},
      {job(R"([{"file": "a.stl", "at": [1, "2"]}])"), "parts[0].at: must be [x, y]"},
      {job(R"([{"file": "a.stl", "rotate": "30"}])"), "parts[0].rotate: must be a number"},
      {job(R"([{"file": "a.stl", "lift": 1}])"), "parts[0].lift: needs 'at'"},
      {job(R"([{"file": "a.stl", "at": [0, 0], "lift": -1}])"), "parts[0].lift: must be >= 0"},
      {job(R"([{"file": "a.stl", "voxel": 0}])"), "parts[0].voxel: must be > 0"},
      {job(R"([{"file": "a.stl", "voxel": 1, "tolerance": 1}])"), "parts[0].tolerance: give"},
      {job(R"([{"file": "a.stl", "units": "cubits"}])"), "parts[0].units: unknown unit"},
      {job(R"([{"file": "a.stl", "name": "../evil"}])"), "parts[0].name: '../evil' must be"},
      {job(R"([{"file": "a.stl", "name": "p"}, {"file": "b.stl", "name": "p"}])"),
       "parts[1].name: 'p' is already used by parts[0]"},
      {R"({"machine": "no-such-machine", "output": "out", "parts": [{"file": "a.stl"}]})",
       "machine: unknown machine 'no-such-machine'"},
      {R"({"machine": 3, "output": "out", "parts": [{"file": "a.stl"}]})", "machine: must be"},
      {R"({"machine": {"profile": "viper-pro-like", "cure_depht": 1}, "output": "out",
           "parts": [{"file": "a.stl"}]})",
       "machine.cure_depht: unknown key"},
      {R"({"machine": {"profile": "viper-pro-like", "cure_depth": -1}, "output": "out",
           "parts": [{"file": "a.stl"}]})",
       "machine.cure_depth: must be > 0"},
      {R"({"machine": {"profile": "viper-pro-like", "calibration_table": "none.csv"},
           "output": "out", "parts": [{"file": "a.stl"}]})",
       "machine.calibration_table: '"},
      {R"({"machine": {"units": "in", "mirror_height": 30}, "output": "out",
           "parts": [{"file": "a.stl"}]})",
       "machine: missing 'beam_radius'"},
      {R"({"machine": "viper-pro-like", "output": "no/such/folder", "parts": [{"file": "a.stl"}]})",
       "output: the parent folder"},
      {R"({"machine": "viper-pro-like", "output": "a.stl", "parts": [{"file": "a.stl"}]})",
       "output: '"},
      {R"({"machine": "viper-pro-like", "output": "out", "voxel": 1, "tolerance": 1,
           "parts": [{"file": "a.stl"}]})",
       "tolerance: give either"},
      {R"({"machine": "viper-pro-like", "output": "out", "adaptivity": 2,
           "parts": [{"file": "a.stl"}]})",
       "adaptivity: must lie in [0, 1]"},
      {R"({"machine": "viper-pro-like", "output": "out", "vdb": "yes",
           "parts": [{"file": "a.stl"}]})",
       "vdb: must be true or false"},
      {R"({"machine": "viper-pro-like", "output": "out", "layers": {"thickness": 0.004},
           "parts": [{"file": "a.stl"}]})",
       "layers: missing 'file'"},
      {R"({"machine": "viper-pro-like", "output": "out",
           "layers": {"file": "p.cli", "format": "xml"}, "parts": [{"file": "a.stl"}]})",
       "layers.format: must be"},
      {R"({"machine": "viper-pro-like", "output": "out",
           "layers": {"file": "p.cli", "thickness": 0}, "parts": [{"file": "a.stl"}]})",
       "layers.thickness: must be > 0"},
  };
  for (const Case& c : cases) {
    const std::string msg = refusal(c.json);
    EXPECT_NE(msg.find("job.json"), std::string::npos) << msg;
    EXPECT_NE(msg.find(c.expect), std::string::npos) << "expected '" << c.expect << "' in: " << msg;
  }
}

TEST(JobFile, OverlappingPartsAreRefused) {
  const JobSpec s = parse(R"({"machine": "viper-pro-like", "output": "out",
      "parts": [{"file": "a.stl"}, {"file": "b.stl"}, {"file": "a.stl", "name": "third"}]})");
  auto box = [](double x0, double y0, double x1, double y1) {
    Box3 b;
    b.expand({x0, y0, 0});
    b.expand({x1, y1, 1});
    return b;
  };
  EXPECT_NO_THROW(checkPartsApart(s, {box(0, 0, 1, 1), box(1, 0, 2, 1), box(0, 1, 1, 2)}));
  try {
    checkPartsApart(s, {box(0, 0, 1, 1), box(2, 0, 3, 1), box(2.5, 0.5, 4, 2)});
    ADD_FAILURE() << "not refused";
  } catch (const BadInput& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("parts[2] ('third') overlaps parts[1] ('b')"), std::string::npos) << msg;
  }
}

TEST(Schedule, NeverExceedsTheBudgetAndRunsEveryTaskOnce) {
  const std::vector<size_t> bytes{5, 3, 4, 2, 6, 1, 7, 3, 2, 5};
  const size_t budget = 8;
  std::mutex m;
  size_t reserved = 0, worst = 0;
  std::vector<int> runs(bytes.size(), 0);
  const ScheduleStats st = runWithinMemoryBudget(bytes, budget, 4, [&](size_t i) {
    {
      std::lock_guard<std::mutex> lock(m);
      reserved += bytes[i];
      worst = std::max(worst, reserved);
      ++runs[i];
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    std::lock_guard<std::mutex> lock(m);
    reserved -= bytes[i];
  });
  EXPECT_LE(worst, budget);
  EXPECT_LE(st.maxReservedBytes, budget);
  EXPECT_GE(st.maxConcurrent, 1);
  EXPECT_LE(st.maxConcurrent, 4);
  for (int r : runs) EXPECT_EQ(r, 1);
}

TEST(Schedule, RunsTasksTogetherWhenTheyFit) {
  // Task 0 waits until task 1 has started: this finishes only if both run at once.
  std::mutex m;
  std::condition_variable cv;
  bool secondStarted = false, sawSecond = false;
  const ScheduleStats st = runWithinMemoryBudget({1, 1}, 2, 2, [&](size_t i) {
    std::unique_lock<std::mutex> lock(m);
    if (i == 1) {
      secondStarted = true;
      cv.notify_all();
    } else {
      sawSecond = cv.wait_for(lock, std::chrono::seconds(20), [&] { return secondStarted; });
    }
  });
  EXPECT_TRUE(sawSecond);
  EXPECT_EQ(st.maxConcurrent, 2);
}

TEST(Schedule, ATaskLargerThanTheBudgetRunsAloneAndErrorsPropagate) {
  const ScheduleStats st = runWithinMemoryBudget({10, 1, 1}, 5, 2, [](size_t) {});
  EXPECT_EQ(st.maxReservedBytes >= 10, true);
  std::atomic<int> ran{0};
  EXPECT_THROW(runWithinMemoryBudget({1, 1, 1, 1}, 1, 1,
                                     [&](size_t i) {
                                       ++ran;
                                       if (i == 1) throw BadInput("part 1 failed");
                                     }),
               BadInput);
  EXPECT_EQ(ran.load(), 2);  // no task starts after a failure
}

/// This process's resident memory now (bytes), from /proc/self/statm.
static size_t residentBytes() {
  std::ifstream statm("/proc/self/statm");
  size_t pages = 0, resident = 0;
  statm >> pages >> resident;
  return resident * size_t(::sysconf(_SC_PAGE_SIZE));
}

TEST(Schedule, AFinishedTasksFreedHeapIsGivenBackBeforeTheNextStarts) {
#if defined(__SANITIZE_ADDRESS__) || !defined(__GLIBC__)
  GTEST_SKIP() << "needs glibc's allocator (AddressSanitizer keeps its own heap)";
#else
  // Task 0 touches 256 MB in 2 KB blocks (an OpenVDB leaf's size) and frees all but the last,
  // which pins the heap's top so free() alone cannot shrink it. Task 1 runs after it (one
  // worker) and sees what stayed resident.
  constexpr size_t kBlock = 2048, kBlocks = (size_t(256) << 20) / kBlock;
  std::vector<char*> blocks;
  size_t before = 0, during = 0, after = 0;
  runWithinMemoryBudget({1, 1}, 2, 1, [&](size_t i) {
    if (i == 0) {
      before = residentBytes();
      blocks.reserve(kBlocks);
      for (size_t k = 0; k < kBlocks; ++k) {
        blocks.push_back(static_cast<char*>(std::malloc(kBlock)));
        std::memset(blocks.back(), int(k), kBlock);
      }
      during = residentBytes();
      for (size_t k = 0; k + 1 < kBlocks; ++k) std::free(blocks[k]);
    } else {
      after = residentBytes();
    }
  });
  std::free(blocks.back());
  ASSERT_GT(during, before + (size_t(200) << 20));  // the blocks were resident
  EXPECT_LT(after, before + (size_t(64) << 20))
      << "resident before " << before << ", with the blocks " << during << ", after " << after;
#endif
}
