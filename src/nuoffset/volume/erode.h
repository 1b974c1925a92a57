/// @file erode.h
/// @brief Erosion of a part level set by a location-dependent cure shape (DESIGN section 3).
#pragma once

#include "nuoffset/shape/cure_shape.h"
#include "nuoffset/volume/level_set.h"
#include "nuoffset/volume/morphology.h"

namespace nuoffset {

/// The toolpath level set phi_H(v) = max over y in E_v of phi_F(y) (world units, negative
/// inside), for every active voxel v of @a part, where E_v is @a shape's cure shape at v's
/// platform position (the grid's world space = platform coordinates).
///
/// The maximum is found exactly for planar and smoothly curved phi_F: seeded with the
/// closed-form support point of the gradient at v (plus fixed directions in leaves where
/// phi_F has kinks, i.e. near edges and corners of F), then refined by the optimality
/// iteration y <- v + u*(grad phi_F(y)); in kinked leaves each voxel then also tries its
/// neighbours' optima (a forward and a backward sweep over the leaf), which finds maxima in
/// basins its own seeds missed. Every evaluated value is a lower bound (y lies in E_v), and
/// phi_F(v) + extent(E_v) is the upper bound that settles deep voxels. The result is *not*
/// a distance field: renormalize before meshing.
///
/// \pre  @a part has uniform voxels, an interior band at least extent(E)/voxel +
///       halfWidth + 1 voxels deep (pass it as options.interiorBand) and an exterior band of
///       at least halfWidth voxels.
/// \return a grid named "toolpath" with the part's topology; voxels outside the output band
///       are inactive and hold +-halfWidth * voxelSize (world units).
///       With @a normals, also the Hermite normals of the result (DESIGN section 7): at every
///       voxel computed exactly, the unit gradient of phi_F at the voxel's maximiser, which is
///       grad phi_H there by the envelope theorem (a grid named "normals"; a leaf whose normals
///       agree within half a degree is one active leaf-sized tile holding their mean).
/// \throw BadInput for non-uniform voxels; Cancelled when options.progress cancels.
openvdb::FloatGrid::Ptr erodeByCureShape(const openvdb::FloatGrid& part, const CureShape& shape,
                                         const MorphologyOptions& options = {},
                                         MorphologyStats* stats = nullptr,
                                         openvdb::Vec3SGrid::Ptr* normals = nullptr);

}  // namespace nuoffset
