#include "nuoffset/atomic_file.h"

#include <chrono>
#include <cstdlib>
#include <thread>

#include <fstream>

#include <unistd.h>

#include <atomic>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <vector>

#include "nuoffset/errors.h"

namespace nuoffset {

namespace fs = std::filesystem;

namespace {
// A fixed table so that a signal handler can walk it without allocating.
constexpr int kMaxPending = 64;
char gPending[kMaxPending][4096];
std::atomic<bool> gUsed[kMaxPending];
std::mutex gMutex;

int registerTemp(const std::string& p) {
  std::lock_guard<std::mutex> lock(gMutex);
  for (int i = 0; i < kMaxPending; ++i) {
    if (!gUsed[i].load() && p.size() < sizeof gPending[i]) {
      std::memcpy(gPending[i], p.c_str(), p.size() + 1);
      gUsed[i].store(true);
      return i;
    }
  }
  return -1;
}
void unregisterTemp(int slot) {
  if (slot >= 0) gUsed[slot].store(false);
}
}  // namespace

void removePendingTemporaries() noexcept {
  for (int i = 0; i < kMaxPending; ++i)
    if (gUsed[i].load()) ::unlink(gPending[i]);
}

void checkOutputPath(const std::string& path, const std::vector<std::string>& inputs) {
  if (path.empty()) throw BadInput("output path is empty");
  const fs::path p(path);
  std::error_code ec;
  if (fs::is_directory(p, ec)) throw BadInput(path + ": output path is a folder, not a file");
  const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  if (!fs::is_directory(dir, ec))
    throw BadInput(path + ": the output folder '" + dir.string() + "' does not exist");
  for (const auto& in : inputs) {
    if (fs::exists(in, ec) && fs::exists(p, ec) && fs::equivalent(in, p, ec))
      throw BadInput(path + ": output would overwrite the input file");
    if (fs::weakly_canonical(in, ec) == fs::weakly_canonical(p, ec))
      throw BadInput(path + ": output would overwrite the input file");
  }
}

void writeAtomically(const std::string& path,
                     const std::function<void(const std::string&)>& write) {
  const fs::path p(path);
  const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  const std::string tmp =
      (dir / ("." + p.filename().string() + ".tmp." + std::to_string(::getpid()))).string();
  const int slot = registerTemp(tmp);
  try {
    write(tmp);
    // Test hook: hold the finished temporary file before the rename, so that tests can
    // interrupt a run at the worst moment and check that nothing partial is left.
    if (const char* pause = std::getenv("NUOFFSET_TEST_PAUSE_BEFORE_RENAME"))
      std::this_thread::sleep_for(std::chrono::duration<double>(std::atof(pause)));
    std::error_code ec;
    fs::rename(tmp, p, ec);
    if (ec) throw IoError(path + ": cannot move the finished file into place: " + ec.message());
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    unregisterTemp(slot);
    throw;
  }
  unregisterTemp(slot);
}

void writeTextAtomically(const std::string& path, const std::string& text,
                         const std::string& what) {
  writeAtomically(path, [&](const std::string& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw IoError(path + ": cannot create " + what + " file");
    out << text;
    out.close();
    if (!out) throw IoError(path + ": write failed");
  });
}

}  // namespace nuoffset
