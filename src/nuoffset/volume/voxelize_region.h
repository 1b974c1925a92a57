/// @file voxelize_region.h
/// @brief Triangle mesh -> its exact signed distance level set on a box of voxels (a tile).
#pragma once

#include "nuoffset/mesh/triangle_mesh.h"
#include "nuoffset/progress.h"
#include "nuoffset/volume/level_set.h"

namespace nuoffset {

/// The part's level set on a box of voxels, for a tile of a part that is too big to voxelize
/// whole: the signed distance (world units, negative inside) of the closed @a mesh at every
/// voxel of @a region (voxel indices, inclusive) within @a band, on voxelizeMesh's lattice.
///
/// Distances: meshToVolume (unsigned, the narrower side's width) over only the triangles
/// near the box, clipped to it, grown to both widths and relaxed to the nearest triangles; the sign
/// comes from ray parity along +z over all of the mesh's triangles in each column
/// (kernel::ColumnParity), so a tile that cuts the part has no wrong sign at the cut. Voxels and
/// leaf slots farther than the band hold -band.interior (inside) or +band.exterior (outside)
/// voxels, world units. Every value, active state and sign in
/// @a region is the same, bit for bit, as in any larger region's run, so tiles agree with the
/// whole part. The values are the exact distances to the nearest triangle (within 1.2e-6
/// voxel of brute force, tests/volume/test_voxelize), which voxelizeMesh's are not: they
/// differ from it by up to a voxel where meshToVolume took a farther triangle.
/// Outside @a region: background. Progress stage: "voxelize".
/// \pre @a mesh is closed (validateMesh).
/// \throw BadInput for a voxel size that is not positive; ResourceLimit when the part lies
/// more than 1e9 voxels from the origin; Cancelled when @a progress cancels.
openvdb::FloatGrid::Ptr voxelizeRegion(const TriangleMesh& mesh, double voxelSize,
                                       const BandWidths& band, const openvdb::CoordBBox& region,
                                       const ProgressFn& progress = {}, double zOffset = 0);

/// The voxels (inclusive index box) where @a mesh's level set with @a band has values: its
/// bounds on voxelizeMesh's lattice grown by the band, rounded out to whole leaves (8 voxels).
openvdb::CoordBBox levelSetBox(const TriangleMesh& mesh, double voxelSize, const BandWidths& band,
                               double zOffset = 0);

}  // namespace nuoffset
