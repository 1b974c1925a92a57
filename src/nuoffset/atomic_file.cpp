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

namespace {
std::string temporaryFor(const std::string& path) {
  const fs::path p(path);
  const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  static std::atomic<unsigned> serial{0};
  std::string name = "." + p.filename().string() + ".tmp." + std::to_string(::getpid());
  if (const unsigned n = serial++) name += "." + std::to_string(n);
  return (dir / name).string();
}

/// Rename the finished temporary @a tmp over @a path. \throw IoError
void moveIntoPlace(const std::string& tmp, const std::string& path) {
  // Test hook: hold the finished temporary file before the rename, so that tests can
  // interrupt a run at the worst moment and check that nothing partial is left.
  if (const char* pause = std::getenv("NUOFFSET_TEST_PAUSE_BEFORE_RENAME"))
    std::this_thread::sleep_for(std::chrono::duration<double>(std::atof(pause)));
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw IoError(path + ": cannot move the finished file into place: " + ec.message());
}
}  // namespace

void writeAtomically(const std::string& path,
                     const std::function<void(const std::string&)>& write) {
  const std::string tmp = temporaryFor(path);
  const int slot = registerTemp(tmp);
  try {
    write(tmp);
    moveIntoPlace(tmp, path);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    unregisterTemp(slot);
    throw;
  }
  unregisterTemp(slot);
}

struct TemporaryFile::Stream {
  std::ofstream out;
};

TemporaryFile::TemporaryFile(std::string path, std::string what)
    : path_(std::move(path)),
      tmp_(temporaryFor(path_)),
      what_(std::move(what)),
      stream_(std::make_unique<Stream>()) {
  slot_ = registerTemp(tmp_);
  stream_->out.open(tmp_, std::ios::binary | std::ios::trunc);
  if (!stream_->out) {
    unregisterTemp(slot_);
    throw IoError(path_ + ": cannot create " + what_ + " file");
  }
}

TemporaryFile::~TemporaryFile() {
  if (committed_) return;
  stream_->out.close();
  std::error_code ec;
  fs::remove(tmp_, ec);
  unregisterTemp(slot_);
}

std::ostream& TemporaryFile::out() {
  return stream_->out;
}

void TemporaryFile::close() {
  if (!stream_->out.is_open()) return;
  stream_->out.close();
  if (!stream_->out) throw IoError(path_ + ": write failed (" + what_ + " file; disk full?)");
}

void TemporaryFile::commit() {
  close();
  moveIntoPlace(tmp_, path_);
  committed_ = true;
  unregisterTemp(slot_);
}

void writeTextAtomically(const std::string& path, const std::string& text,
                         const std::string& what) {
  writeAtomically(path, [&](const std::string& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw IoError(path + ": cannot create " + what + " file");
    out << text;
    out.close();
    if (!out) throw IoError(path + ": write failed (" + what + " file; disk full?)");
  });
}

}  // namespace nuoffset
