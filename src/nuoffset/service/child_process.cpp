#include "nuoffset/service/child_process.h"

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <regex>

#include "nuoffset/errors.h"

namespace nuoffset {

CliMessage lastCliMessage(const std::string& tail) {
  CliMessage out;
  std::string ours, last;
  size_t pos = 0;
  while (pos < tail.size()) {
    size_t nl = tail.find('\n', pos);
    if (nl == std::string::npos) nl = tail.size();
    const std::string line = tail.substr(pos, nl - pos);
    if (line.rfind("vdb_nuoffset: ", 0) == 0) ours = line.substr(14);
    if (!line.empty()) last = line;
    pos = nl + 1;
  }
  if (ours.empty()) {
    out.message = last;
    return out;
  }
  out.message = ours;
  for (const char* kind : {"error", "I/O error", "refused", "internal error"}) {
    const std::string prefix = std::string(kind) + ": ";
    if (ours.rfind(prefix, 0) == 0) {
      out.kind = kind;
      out.message = ours.substr(prefix.size());
      break;
    }
  }
  static const std::regex kPath(
      R"(^job\.json: ([A-Za-z_][A-Za-z0-9_]*(\[[0-9]+\])?(\.[A-Za-z_][A-Za-z0-9_]*(\[[0-9]+\])?)*)[: ])");
  std::smatch m;
  if (std::regex_search(out.message, m, kPath)) out.path = m[1];
  return out;
}

std::vector<std::string> workerCommand(const std::string& executable, size_t budgetBytes) {
  char gib[64];
  std::snprintf(gib, sizeof gib, "%.9f", (double(budgetBytes) + double(1 << 20)) / double(1 << 30));
  return {executable, "--progress-json", "--memory-budget", gib};
}

ChildProcess::ChildProcess(const std::vector<std::string>& argv, const std::string& cwd) {
  // Everything the child needs is built before fork: after it, only async-signal-safe calls.
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  int pipeFds[2];
  if (::pipe2(pipeFds, O_CLOEXEC) != 0)
    throw IoError(std::string("cannot create a pipe for a job process: ") + std::strerror(errno));
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(pipeFds[0]);
    ::close(pipeFds[1]);
    throw IoError(std::string("cannot start a job process: ") + std::strerror(errno));
  }
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(127);  // the server died before prctl
    sigset_t none;
    sigemptyset(&none);
    ::sigprocmask(SIG_SETMASK, &none, nullptr);  // the server blocks SIGTERM in its threads
    ::signal(SIGPIPE, SIG_DFL);
    ::dup2(pipeFds[1], 2);
    const int devNull = ::open("/dev/null", O_RDWR);
    if (devNull >= 0) {
      ::dup2(devNull, 0);
      ::dup2(devNull, 1);
    }
    if (::chdir(cwd.c_str()) != 0) ::_exit(126);
    ::execv(args[0], args.data());
    ::_exit(127);
  }
  ::close(pipeFds[1]);
  pid_ = pid;
  err_ = pipeFds[0];
}

ChildProcess::~ChildProcess() {
  if (err_ >= 0) ::close(err_);
  if (!reaped_ && pid_ > 0) {
    ::kill(pid_, SIGKILL);
    int status = 0;
    while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
  }
}

ChildExit ChildProcess::wait(const std::function<void(const std::string&)>& onLine) {
  ChildExit out;
  std::string pending;
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(err_, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    pending.append(buf, size_t(n));
    size_t start = 0, nl;
    while ((nl = pending.find('\n', start)) != std::string::npos) {
      const std::string line = pending.substr(start, nl - start);
      start = nl + 1;
      if (!line.empty() && line[0] == '{') {
        if (onLine) onLine(line);
      } else if (!line.empty()) {
        out.tail += line + "\n";
        if (out.tail.size() > 8192) out.tail.erase(0, out.tail.size() - 8192);
      }
    }
    pending.erase(0, start);
  }
  if (!pending.empty() && pending[0] != '{') out.tail += pending;
  int status = 0;
  while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
  }
  reaped_ = true;
  if (WIFEXITED(status)) out.code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) out.signal = WTERMSIG(status);
  return out;
}

void ChildProcess::terminate() const {
  if (!reaped_ && pid_ > 0) ::kill(pid_, SIGTERM);
}
void ChildProcess::kill() const {
  if (!reaped_ && pid_ > 0) ::kill(pid_, SIGKILL);
}

}  // namespace nuoffset
