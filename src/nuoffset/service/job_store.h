/// @file job_store.h
/// @brief The service's durable job table: one SQLite database (WAL mode, synchronous FULL)
/// in the data folder. A row is written before a job is acknowledged, so an accepted job
/// survives any crash of the server.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace nuoffset {

/// Where a job is in its life. Done, Failed and Cancelled are final.
enum class JobState { Queued, Running, Done, Failed, Cancelled };

/// "queued", "running", "done", "failed", "cancelled".
const char* jobStateName(JobState state);

/// One result file of a finished job, as checksummed when the job finished.
struct StoredFile {
  std::string name;    ///< relative to the job's result folder ("part.stl", "svg/layer_0001.svg")
  uint64_t size = 0;   ///< bytes
  std::string sha256;  ///< lowercase hex
};

/// One job as stored.
struct JobRecord {
  std::string id;    ///< 32 hex digits (128 random bits)
  std::string name;  ///< the submitter's label (the job file's upload name), for lists
  JobState state = JobState::Queued;
  double created = 0, started = 0, finished = 0;  ///< Unix seconds; 0 = not yet
  int parts = 0;                                  ///< parts in the job
  uint64_t estimateBytes = 0;                     ///< memory the job reserves when it runs
  int attempts = 0;               ///< runs started (a re-run after a crash adds one)
  std::string error;              ///< why it failed ("" otherwise)
  std::string errorPath;          ///< JSON path the error names ("" = none)
  std::vector<StoredFile> files;  ///< results (Done only)
};

/// Counts and totals for /metrics.
struct StoreTotals {
  std::map<JobState, int64_t> jobs;  ///< jobs per state
  uint64_t resultBytes = 0;          ///< bytes of every finished job's results
};

/// The job table. Every method is thread-safe (one connection, serialized).
class JobStore {
 public:
  /// Open (or create) the store at @a path.
  /// \throw IoError naming the file when SQLite cannot open or set it up.
  explicit JobStore(const std::string& path);
  ~JobStore();
  JobStore(const JobStore&) = delete;
  JobStore& operator=(const JobStore&) = delete;

  /// Add a new job (state as given). Durable when it returns.
  /// \throw IoError (disk full, I/O error): the job is not stored.
  void insert(const JobRecord& job);
  std::optional<JobRecord> get(const std::string& id) const;
  /// The newest @a limit jobs, newest first.
  std::vector<JobRecord> list(size_t limit) const;
  /// Ids of the queued jobs, oldest first.
  std::vector<std::string> queuedIds() const;
  /// Jobs left Running by a previous server process (it died): back to Queued.
  /// \return their ids
  std::vector<std::string> requeueInterrupted();

  void markRunning(const std::string& id, double now);
  void markQueued(const std::string& id);
  /// Final states; \p files only for Done.
  void markDone(const std::string& id, double now, const std::vector<StoredFile>& files);
  void markFailed(const std::string& id, double now, const std::string& error,
                  const std::string& errorPath);
  void markCancelled(const std::string& id, double now);

  /// Ids of jobs in a final state that finished before @a unixTime.
  std::vector<std::string> finishedBefore(double unixTime) const;
  /// Forget a job (its row only; the caller removes its folder afterwards).
  void remove(const std::string& id);

  StoreTotals totals() const;
  /// SQLite's `PRAGMA integrity_check` ("ok" when sound).
  std::string integrityCheck() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace nuoffset
