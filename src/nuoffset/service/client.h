/// @file client.h
/// @brief The service's client for scripts (`vdb_nuoffset submit`): upload a job file and the
/// files it names, follow the job, download its results.
#pragma once

#include <functional>
#include <string>

namespace nuoffset {

struct SubmitOptions {
  std::string server;     ///< "http://host:port"
  std::string tokenFile;  ///< bearer token file (its first token); "" = none
  std::string jobFile;    ///< a job file as `job` reads it (paths relative to it)
  bool wait = false;      ///< follow the job to its end
  std::string outputDir;  ///< download the results here (implies wait); "" = none
  double pollSeconds = 0.5;
};

/// What a submission ended in.
struct SubmitOutcome {
  std::string id;
  std::string state;  ///< the last state seen ("queued" unless waited)
  std::string error;  ///< the job's error (state "failed")
  size_t filesDownloaded = 0;
};

/// Submit @a options.jobFile: its parts' meshes (and a machine profile file, calibration
/// table or sampled profiles it names) are uploaded under their file names, and the job JSON
/// is rewritten to name them so. Downloads are checked against the server's SHA-256 and
/// renamed into place only when complete.
/// \throw BadInput for a bad job file or a job the server refuses (its message, HTTP 4xx);
/// IoError when the server cannot be reached or a download fails.
SubmitOutcome submitJob(
    const SubmitOptions& options,
    const std::function<void(const std::string& state, double progress)>& onProgress = {});

}  // namespace nuoffset
