// The erosion: the cure-shape kernel in its Erode mode over every leaf of the part.
#include "nuoffset/volume/erode.h"

#include <functional>

#include "nuoffset/volume/kernel/cure_kernel.h"
#include "nuoffset/volume/kernel/leaf_driver.h"

namespace nuoffset {

openvdb::FloatGrid::Ptr erodeByCureShape(const openvdb::FloatGrid& part, const CureShape& shape,
                                         const MorphologyOptions& options, MorphologyStats* stats) {
  kernel::checkUniform(part, "erodeByCureShape");
  const kernel::CureKernel<kernel::Morphology::Erode> erosion(part, shape, options);
  return kernel::cookLeaves(
      part, std::cref(erosion), options.progress,
      {"erode", "toolpath", "cancelled during erosion", erosion.constants().background}, stats);
}

}  // namespace nuoffset
