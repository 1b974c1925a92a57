// JobStore: rows survive reopening, states move as the scheduler moves them, interrupted
// jobs are queued again, totals and integrity.
#include <gtest/gtest.h>

#include <filesystem>

#include "helpers/mesh_checks.h"
#include "nuoffset/errors.h"
#include "nuoffset/service/job_store.h"

namespace fs = std::filesystem;
using namespace nuoffset;

namespace {

JobRecord job(const std::string& id, double created) {
  JobRecord r;
  r.id = id;
  r.name = id + ".stl";
  r.created = created;
  r.parts = 2;
  r.estimateBytes = 12345;
  return r;
}

}  // namespace

TEST(JobStore, RowsSurviveReopeningAndStatesMove) {
  const std::string path = checks::scratchDir("store_reopen") + "/store.sqlite";
  {
    JobStore s(path);
    s.insert(job("a", 1));
    s.insert(job("b", 2));
    s.insert(job("c", 3));
    s.markRunning("a", 10);
    s.markRunning("b", 11);
    s.markDone("b", 12, {{"b.stl", 100, "ab"}, {"svg/layer_00001.svg", 7, "cd"}});
    s.markFailed("c", 13, "job.json: parts[0].at: must be [x, y]", "parts[0].at");
  }
  JobStore s(path);  // a new process: "a" was left running
  EXPECT_EQ(s.requeueInterrupted(), std::vector<std::string>{"a"});
  const auto a = s.get("a");
  ASSERT_TRUE(a);
  EXPECT_EQ(a->state, JobState::Queued);
  EXPECT_EQ(a->attempts, 1);
  EXPECT_EQ(a->started, 0);
  EXPECT_EQ(s.queuedIds(), std::vector<std::string>{"a"});
  const auto b = s.get("b");
  ASSERT_TRUE(b);
  EXPECT_EQ(b->state, JobState::Done);
  ASSERT_EQ(b->files.size(), 2u);
  EXPECT_EQ(b->files[1].name, "svg/layer_00001.svg");
  EXPECT_EQ(b->files[1].size, 7u);
  EXPECT_EQ(b->files[0].sha256, "ab");
  EXPECT_EQ(b->estimateBytes, 12345u);
  EXPECT_EQ(b->parts, 2);
  const auto c = s.get("c");
  EXPECT_EQ(c->state, JobState::Failed);
  EXPECT_EQ(c->errorPath, "parts[0].at");
  EXPECT_FALSE(s.get("nope"));
  const auto list = s.list(2);
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[0].id, "c");  // newest first
  const StoreTotals t = s.totals();
  EXPECT_EQ(t.jobs.at(JobState::Queued), 1);
  EXPECT_EQ(t.jobs.at(JobState::Done), 1);
  EXPECT_EQ(t.resultBytes, 107u);
  s.markCancelled("a", 20);
  EXPECT_EQ(s.get("a")->state, JobState::Cancelled);
  EXPECT_TRUE(s.queuedIds().empty());
  EXPECT_EQ(s.integrityCheck(), "ok");
  // Final jobs finished before a time: b (12), c (13), a (cancelled at 20).
  EXPECT_EQ(s.finishedBefore(13.5).size(), 2u);
  EXPECT_EQ(s.finishedBefore(100).size(), 3u);
  s.remove("b");
  EXPECT_FALSE(s.get("b"));
  EXPECT_EQ(s.finishedBefore(100).size(), 2u);
}

TEST(JobStore, DuplicateIdIsRefused) {
  const std::string path = checks::scratchDir("store_dup") + "/store.sqlite";
  JobStore s(path);
  s.insert(job("a", 1));
  EXPECT_THROW(s.insert(job("a", 2)), IoError);
}

TEST(JobStore, UnopenableFileNamesIt) {
  try {
    JobStore s("/nonexistent_folder_for_nuoffset/store.sqlite");
    FAIL() << "opened";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent_folder_for_nuoffset/store.sqlite"),
              std::string::npos);
  }
}
