/// @file submission.h
/// @brief A submitted job checked and stored before it is acknowledged: names sanitized,
/// sizes and depth capped, the job validated by the CLI's own rules (a `job --dry-run` of the
/// stored files, so messages and JSON paths are the CLI's), then the inputs flushed to disk
/// and moved into the job's folder.
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "nuoffset/service/job_store.h"

namespace nuoffset {

/// Limits and places for submissions.
struct SubmissionLimits {
  std::string dataDir;           ///< the service's data folder
  std::string executable;        ///< this program (runs the dry run)
  size_t memoryBudget = 0;       ///< bytes: the server's; a part that cannot fit is refused
  size_t maxParts = 100;         ///< parts per job
  size_t maxTriangles = 20'000'000;  ///< triangles per mesh
  int maxJsonDepth = 32;         ///< nesting of the job JSON
  size_t maxJobJsonBytes = 1 << 20;  ///< size of the job JSON
};

/// A refused submission: the HTTP status (400, 413, 507), the message, and the JSON path it
/// names ("" = none).
class SubmissionError : public std::runtime_error {
 public:
  SubmissionError(int status, const std::string& message, const std::string& path = "")
      : std::runtime_error(message), status_(status), path_(path) {}
  int status() const { return status_; }
  const std::string& path() const { return path_; }

 private:
  int status_;
  std::string path_;
};

/// One uploaded file (a mesh, a calibration table, sampled profiles).
struct Upload {
  std::string name;     ///< the upload's file name, as the job file refers to it
  std::string content;  ///< its bytes
};

/// Check @a jobJson (the `job` file format; meshes named by upload name) and @a uploads,
/// store them as `jobs/ID/input` under the data folder, and return the job to insert (state
/// Queued, with its memory reservation). \throw SubmissionError
JobRecord acceptSubmission(const std::string& jobJson, const std::vector<Upload>& uploads,
                           const SubmissionLimits& limits);

/// The machine names a job may use: the built-in profiles and `DATA/machines/*.json`.
std::vector<std::string> knownMachines(const std::string& dataDir);

}  // namespace nuoffset
