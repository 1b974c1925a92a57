/// @file submission.h
/// @brief A submitted job checked and stored before it is acknowledged: names sanitized,
/// sizes and depth capped, the job validated by the CLI's own rules (a `job --dry-run` of the
/// stored files, so messages and JSON paths are the CLI's), then the inputs flushed to disk
/// and moved into the job's folder.
#pragma once

#include <cstddef>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "nuoffset/service/job_store.h"

namespace nuoffset {

/// Limits and places for submissions.
struct SubmissionLimits {
  std::string dataDir;               ///< the service's data folder
  std::string executable;            ///< this program (runs the dry run)
  size_t memoryBudget = 0;           ///< bytes: the server's; a part that cannot fit is refused
  size_t maxParts = 100;             ///< parts per job
  size_t maxTriangles = 20'000'000;  ///< triangles per mesh
  int maxJsonDepth = 32;             ///< nesting of the job JSON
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

/// A submission as it arrives: its files streamed into `incoming/ID` under the data folder as
/// the request is read (the server never holds an upload in memory), the job JSON kept
/// (capped at SubmissionLimits::maxJobJsonBytes). Unless accept() succeeds, the folder is
/// removed when the object dies.
class IncomingSubmission {
 public:
  /// \throw SubmissionError 507 when the folder cannot be created
  explicit IncomingSubmission(const SubmissionLimits& limits);
  ~IncomingSubmission();
  IncomingSubmission(const IncomingSubmission&) = delete;
  IncomingSubmission& operator=(const IncomingSubmission&) = delete;

  /// A new multipart part: field "job" is the job JSON; any other is a file named by its
  /// file name (else its field name).
  /// \throw SubmissionError 400 for an unsafe or repeated name
  void beginPart(const std::string& field, const std::string& filename);
  /// More bytes of the current part.
  /// \throw SubmissionError 413 when the job JSON outgrows its cap, 507 when a write fails
  void append(const char* data, size_t size);
  /// Check the job (names, caps, the CLI's dry run), flush and move the inputs to
  /// `jobs/ID/input`, and return the job to insert (Queued, with its reservation).
  /// \throw SubmissionError
  JobRecord accept();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The server's own profile NAME, `DATA/machines/NAME.json` as an absolute path ("" when the
/// server holds none by that name: a built-in one, or unknown).
std::string heldMachineProfile(const std::string& dataDir, const std::string& name);

/// The machine names a job may use: the built-in profiles and `DATA/machines/*.json`.
std::vector<std::string> knownMachines(const std::string& dataDir);

}  // namespace nuoffset
