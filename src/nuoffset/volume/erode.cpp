// The erosion: the cure-shape kernel in its Erode mode over every leaf of the part.
#include "nuoffset/volume/erode.h"

#include <functional>

#include "nuoffset/volume/kernel/cure_kernel.h"
#include "nuoffset/volume/kernel/leaf_driver.h"
#include "nuoffset/volume/kernel/normal_recorder.h"

namespace nuoffset {

openvdb::FloatGrid::Ptr erodeByCureShape(const openvdb::FloatGrid& part, const CureShape& shape,
                                         const MorphologyOptions& options, MorphologyStats* stats,
                                         openvdb::Vec3SGrid::Ptr* normals) {
  kernel::checkUniform(part, "erodeByCureShape");
  kernel::CureKernel<kernel::Morphology::Erode> erosion(part, shape, options);
  kernel::NormalRecorder recorder;
  if (normals) erosion.recordNormals(&recorder);
  openvdb::FloatGrid::Ptr out = kernel::cookLeaves(
      part, std::cref(erosion), options.progress,
      {"erode", "toolpath", "cancelled during erosion", erosion.constants().background,
       options.region ? &*options.region : nullptr},
      stats);
  if (normals) *normals = recorder.grid(part.transform());
  return out;
}

}  // namespace nuoffset
