/// @file voxelize.h
/// @brief Triangle mesh -> narrow-band signed distance level set.
#pragma once

#include "nuoffset/mesh/triangle_mesh.h"
#include "nuoffset/progress.h"
#include "nuoffset/volume/level_set.h"

namespace nuoffset {

/// Signed distance level set of a closed mesh (world units, negative inside), on the lattice
/// whose voxel centres are at integer multiples of @a voxelSize (world units), shifted up by
/// @a zOffset (world units; the layered simulation puts layer planes between voxel rows).
/// Wraps OpenVDB's meshToVolume; the mesh must be closed (validate it first).
/// Progress stage: "voxelize".
openvdb::FloatGrid::Ptr voxelizeMesh(const TriangleMesh& mesh, double voxelSize,
                                     const BandWidths& band, const ProgressFn& progress = {},
                                     double zOffset = 0);

}  // namespace nuoffset
