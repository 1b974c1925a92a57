/// @file job_queue.h
/// @brief The service's scheduler: queued jobs start oldest first as the memory budget allows
/// (the rule of runWithinMemoryBudget: the first queued job whose reservation fits beside the
/// running ones starts next; one that fits alone starts when nothing runs), each in its own
/// process (ChildProcess) with its reservation as that process's --memory-budget.
///
/// Folders under the data folder: `jobs/ID/input` (the stored upload), `jobs/ID/work` (the
/// running job's outputs, never shown), `jobs/ID/results` (renamed into place, checksummed,
/// when the job is done).
#pragma once

#include <cstddef>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "nuoffset/service/job_store.h"

namespace nuoffset {

struct JobQueueOptions {
  std::string dataDir;      ///< the service's data folder
  std::string executable;   ///< this program (runs `job` in the child)
  size_t memoryBudget = 0;  ///< bytes, shared by every running job
  int maxRunning = 2;       ///< jobs at once at most (each uses every core it is given)
  double keepSeconds = 0;   ///< finished jobs and their files are deleted after this; 0 = kept
};

/// A running job's progress, as its process last reported it.
struct JobProgressState {
  double fraction = 0;  ///< 0-1
  std::string stage;    ///< the last stage named ("erode", "mesh", ...)
  int partsDone = 0, parts = 0;
  double started = 0;  ///< Unix seconds
};

/// What /metrics reads off the queue.
struct QueueTotals {
  size_t queued = 0, running = 0;
  size_t reservedBytes = 0;
  std::map<std::string, double> stageSeconds;  ///< finished jobs' stage wall times, summed
};

class JobQueue {
 public:
  /// Jobs the store holds as Running (a previous server died) are queued again first.
  JobQueue(JobStore& store, JobQueueOptions options);
  /// Stops at once: running processes are killed and their jobs left queued.
  ~JobQueue();

  /// A job just stored as Queued.
  void enqueue(const std::string& id);

  enum class CancelOutcome { Cancelled, Stopping, NotFound, AlreadyFinal };
  /// Cancel a queued job, or stop a running one (its process gets SIGTERM; the job becomes
  /// Cancelled with no result when it has stopped).
  CancelOutcome cancel(const std::string& id);

  /// The progress of a running job (nullopt if it is not running).
  std::optional<JobProgressState> progress(const std::string& id) const;
  QueueTotals totals() const;

  /// Start no new job; wait up to @a seconds for the running ones, then stop them and leave
  /// them queued for the next start.
  void drain(double seconds);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Unix time in seconds.
double unixSeconds();

}  // namespace nuoffset
