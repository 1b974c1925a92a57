#include "nuoffset/progress.h"

#include <string>

#include "nuoffset/errors.h"

namespace nuoffset {

void reportProgress(const ProgressFn& fn, std::string_view stage, double fraction) {
  if (fn && !fn(stage, fraction)) {
    throw Cancelled("cancelled during stage '" + std::string(stage) + "'");
  }
}

}  // namespace nuoffset
