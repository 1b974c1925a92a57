/// @file progress.h
/// @brief Progress reporting, cancellation and stage timings of long operations.
#pragma once

#include <functional>
#include <string>
#include <string_view>

namespace nuoffset {

/// Called with the name of the running stage and its completed fraction in [0, 1].
/// Return false to cancel; the operation then throws nuoffset::Cancelled.
/// A default-constructed (empty) ProgressFn is a no-op.
using ProgressFn = std::function<bool(std::string_view stage, double fraction)>;

/// Invoke @a fn if set; throw Cancelled if it asks to stop.
void reportProgress(const ProgressFn& fn, std::string_view stage, double fraction);

/// Wall time of one pipeline stage.
struct StageTiming {
  std::string stage;
  double seconds = 0;  ///< wall-clock seconds
};

}  // namespace nuoffset
