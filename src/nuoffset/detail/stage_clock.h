/// @file stage_clock.h
/// @brief Wall time per pipeline stage, appended to a result's timings (internal).
#pragma once

#include <chrono>
#include <string>
#include <vector>

#include "nuoffset/progress.h"

namespace nuoffset::detail {

/// Each stop() records the time since the previous stop() (or construction) under a name.
class StageClock {
 public:
  explicit StageClock(std::vector<StageTiming>& out) : out_(out) {}
  void stop(const std::string& stage) {
    const auto now = std::chrono::steady_clock::now();
    out_.push_back({stage, std::chrono::duration<double>(now - last_).count()});
    last_ = now;
  }

 private:
  std::vector<StageTiming>& out_;
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

}  // namespace nuoffset::detail
