/// @file child_process.h
/// @brief A job's worker process: this program's own `job` subcommand, started in the job's
/// input folder with its stderr on a pipe. Each job runs in its own process, so a crash or an
/// out-of-memory kill takes down one job, never the server, and the process's peak memory is
/// the job's alone.
#pragma once

#include <sys/types.h>

#include <atomic>
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace nuoffset {

/// How a child ended.
struct ChildExit {
  int code = -1;     ///< exit code, or -1 if killed
  int signal = 0;    ///< the signal that killed it (0 = exited)
  std::string tail;  ///< the last lines it wrote that were not progress (up to 8 KiB)
};

/// The last message the CLI printed ("vdb_nuoffset: error: job.json: parts[2].at: ..."): its
/// kind ("error", "I/O error", "refused", "internal error"; "" when the line is not the
/// CLI's), the message after it, and the JSON path it names ("parts[2].at"; "" = none).
struct CliMessage {
  std::string kind, message, path;
};
CliMessage lastCliMessage(const std::string& tail);

/// The start of every worker's command line: @a executable --progress-json --memory-budget
/// GIB, where GIB is @a budgetBytes rounded up (one MiB more) so that the worker allows at
/// least @a budgetBytes. The subcommand and its arguments follow.
std::vector<std::string> workerCommand(const std::string& executable, size_t budgetBytes);

class ChildProcess {
 public:
  /// Start @a argv (argv[0] the executable) in folder @a cwd. The child dies with the thread
  /// that started it (PR_SET_PDEATHSIG), so start it from a thread that lives as long as the
  /// server. \throw IoError when the process cannot be created
  ChildProcess(const std::vector<std::string>& argv, const std::string& cwd);
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  pid_t pid() const { return pid_; }
  /// Read stderr to its end, calling @a onLine for every line that starts with '{' (a
  /// progress record); the others are kept for ChildExit::tail. Then wait for the exit.
  ChildExit wait(const std::function<void(const std::string&)>& onLine);
  /// Ask it to stop (SIGTERM: the CLI removes its temporaries and exits 143).
  void terminate() const;
  void kill() const;

 private:
  pid_t pid_ = -1;
  int err_ = -1;
  std::atomic<bool> reaped_{false};
};

}  // namespace nuoffset
