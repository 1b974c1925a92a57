/// @file progress_relay.h
/// @brief (internal) A ProgressFn shared by worker threads: serialised calls, sticky cancel.
#pragma once

#include <atomic>
#include <mutex>

#include "nuoffset/progress.h"

namespace nuoffset::detail {

/// \pre @a fn outlives the relay (it is held by reference; a temporary does not compile).
class ProgressRelay {
 public:
  ProgressRelay(const ProgressFn& fn, const char* stage) : fn_(fn), stage_(stage) {}
  ProgressRelay(ProgressFn&&, const char*) = delete;

  /// Pass @a fraction on (one call at a time); returns false once the callback cancelled.
  bool report(double fraction) {
    if (fn_) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!cancelled_.load() && !fn_(stage_, fraction)) cancelled_ = true;
    }
    return !cancelled_.load();
  }
  bool cancelled() const { return cancelled_.load(); }
  bool active() const { return bool(fn_); }

 private:
  const ProgressFn& fn_;
  const char* stage_;
  std::atomic<bool> cancelled_{false};
  std::mutex mutex_;
};

}  // namespace nuoffset::detail
