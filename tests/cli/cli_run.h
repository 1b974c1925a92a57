// Running the CLI from the tests: one helper for every CLI test file.
#pragma once

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "helpers/mesh_checks.h"

#ifndef NUOFFSET_CLI
#define NUOFFSET_CLI "vdb_nuoffset"
#endif

namespace checks {

/// Exit code of a shell command (-1 if it did not exit normally).
inline int shell(const std::string& cmd) {
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// Outcome of one CLI run: exit code and stderr.
struct CliRun {
  int code;
  std::string err;
};

/// Run `vdb_nuoffset ARGS`, stdout discarded, stderr captured (in a per-process folder:
/// CTest runs the tests of a file in parallel processes).
inline CliRun runCli(const std::string& args) {
  const std::string errFile = scratchDir("cli_stderr_" + std::to_string(::getpid())) + "/err.txt";
  const int code = shell(std::string(NUOFFSET_CLI) + " " + args + " 2>" + errFile + " >/dev/null");
  std::ifstream in(errFile);
  return {code, std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>())};
}

/// The bytes of a file ("" if it cannot be read).
inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

/// Regular files below @a dir.
inline size_t filesIn(const std::string& dir) {
  size_t n = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) n += e.is_regular_file();
  return n;
}

/// A fresh scratch folder @a name holding the demo parts (`make-demo`).
inline std::string demoFolder(const std::string& name) {
  const std::string d = scratchDir(name);
  for (auto& e : std::filesystem::directory_iterator(d)) std::filesystem::remove_all(e.path());
  if (shell(std::string(NUOFFSET_CLI) + " -q make-demo " + d) != 0) return "";
  return d;
}

}  // namespace checks
