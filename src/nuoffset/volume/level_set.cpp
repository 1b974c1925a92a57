#include "nuoffset/volume/level_set.h"

#include <mutex>

namespace nuoffset {

void initializeOpenVdb() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

}  // namespace nuoffset
