/// @file server.h
/// @brief `vdb_nuoffset serve`: the offset service. HTTP/JSON (cpp-httplib) over a durable
/// job store (SQLite, job_store.h), the memory-budget scheduler (job_queue.h), and the web
/// page (assets/web). Routes: README, "The offset service".
#pragma once

#include <cstddef>
#include <string>

namespace nuoffset {

struct ServeOptions {
  std::string dataDir;                 ///< store, uploads and results (created if missing)
  std::string bind = "127.0.0.1";      ///< address to listen on
  int port = 8080;                     ///< 0 = any free port (printed at start)
  std::string tokenFile;               ///< bearer tokens, one per line; "" = none (loopback only)
  size_t memoryBudget = 0;             ///< bytes for all running jobs; 0 = 90% of free memory
  size_t maxQueue = 1000;              ///< queued jobs before 429
  size_t maxUploadBytes = 256u << 20;  ///< request body before 413
  size_t maxParts = 100;               ///< parts per job
  size_t maxTriangles = 20'000'000;    ///< triangles per mesh
  int maxJsonDepth = 32;               ///< nesting of a job JSON
  int maxRunning = 2;                  ///< jobs at once at most
  double drainSeconds = 60;            ///< SIGTERM: wait this long for running jobs
  double keepDays = 0;                 ///< delete finished jobs after this many days; 0 = keep
  std::string executable;              ///< this program (runs each job in its own process)
  std::string webDir;                  ///< the page's files; "" = assets/web
  bool quiet = false;                  ///< no request log on stderr
};

/// Run the service until SIGTERM or SIGINT, then drain: no new job starts, running ones get
/// ServeOptions::drainSeconds to finish and are re-queued otherwise.
/// \pre no other thread runs yet (the signals are blocked in every thread started here)
/// \throw BadInput for options that cannot work (a non-loopback bind without a token file,
/// an empty or unreadable token file); IoError when the store or the port cannot be opened.
void serve(const ServeOptions& options);

}  // namespace nuoffset
