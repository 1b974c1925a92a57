/// @file compensation_field.h
/// @brief The local offset of the part's surface, for colouring in Houdini or Blender.
#pragma once

#include "nuoffset/shape/cure_shape.h"
#include "nuoffset/volume/level_set.h"

namespace nuoffset {

/// The local offset sigma_v(n) (world units, >= 0: how far the surface moves inward), with n
/// the part's outward normal (normalized gradient of @a part), on the part's voxels within
/// @a bandVoxels (voxels) of its surface; 0 and inactive elsewhere.
/// \throw BadInput for non-uniform voxels.
openvdb::FloatGrid::Ptr compensationField(const openvdb::FloatGrid& part, const CureShape& shape,
                                          double bandVoxels);

}  // namespace nuoffset
