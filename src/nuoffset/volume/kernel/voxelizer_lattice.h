/// @file voxelizer_lattice.h
/// @brief (internal, volume/) What both voxelizers share: their lattice and the bridge from
/// OpenVDB's interrupter protocol to a ProgressFn.
#pragma once

#include <openvdb/openvdb.h>

#include <algorithm>
#include <cmath>

#include "nuoffset/detail/progress_relay.h"
#include "nuoffset/errors.h"
#include "nuoffset/mesh/triangle_mesh.h"
#include "nuoffset/volume/level_set.h"

namespace nuoffset::kernel {

/// Bridges OpenVDB's interrupter protocol to a ProgressFn (called from worker threads).
/// \pre @a fn outlives the interrupter (held by reference; a temporary does not compile).
class ProgressInterrupter {
 public:
  ProgressInterrupter(const ProgressFn& fn, const char* stage) : relay_(fn, stage) {}
  ProgressInterrupter(ProgressFn&&, const char*) = delete;
  void start(const char* = nullptr) { relay_.report(0.0); }
  void end() { relay_.report(1.0); }
  bool wasInterrupted(int percent = -1) {
    if (percent >= 0) relay_.report(percent / 100.0);
    return relay_.cancelled();
  }
  bool cancelled() const { return relay_.cancelled(); }

 private:
  detail::ProgressRelay relay_;
};

/// The voxelizers' lattice for @a mesh: voxel centres at multiples of @a voxelSize (world
/// units), shifted up by @a zOffset. \throw BadInput for a voxel that is not positive;
/// ResourceLimit when the part lies more than 1e9 voxels from the origin.
inline openvdb::math::Transform::Ptr voxelizerTransform(const TriangleMesh& mesh, double voxelSize,
                                                        double zOffset) {
  initializeOpenVdb();
  if (!(voxelSize > 0) || !std::isfinite(voxelSize)) throw BadInput("voxel size must be > 0");
  const Box3 b = mesh.bounds();
  const double maxIndex = std::max({std::fabs(b.min.x), std::fabs(b.min.y), std::fabs(b.min.z),
                                    std::fabs(b.max.x), std::fabs(b.max.y), std::fabs(b.max.z)}) /
                          voxelSize;
  if (maxIndex > 1e9)
    throw ResourceLimit("the part spans more than 1e9 voxels from the origin; use a larger voxel");
  auto xform = openvdb::math::Transform::createLinearTransform(voxelSize);
  if (zOffset != 0) xform->postTranslate(openvdb::Vec3d(0, 0, zOffset));
  return xform;
}

}  // namespace nuoffset::kernel
