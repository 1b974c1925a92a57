/// @file voxelize.h
/// @brief Triangle mesh -> narrow-band signed distance level set.
#pragma once

#include "nuoffset/mesh/triangle_mesh.h"
#include "nuoffset/progress.h"
#include "nuoffset/volume/level_set.h"

namespace nuoffset {

/// A mesh as OpenVDB's meshToVolume reads it: points in index space (voxel units), in
/// double precision (float world coordinates lose a thousandth of a voxel at platform
/// scale), shifted down by @a zOffset (world units) first. What voxelizeMesh passes to
/// meshToVolume; tests and the benchmark use it to call meshToVolume on the same input.
struct IndexSpaceMesh {
  const TriangleMesh& mesh;
  double invDx;  ///< 1 / voxel size (world units)
  double zOffset = 0;
  size_t polygonCount() const { return mesh.triangles.size(); }
  size_t pointCount() const { return mesh.vertices.size(); }
  size_t vertexCount(size_t) const { return 3; }
  void getIndexSpacePoint(size_t n, size_t v, openvdb::Vec3d& pos) const {
    const Vec3& p = mesh.vertices[mesh.triangles[n][v]];
    pos = openvdb::Vec3d(p.x * invDx, p.y * invDx, (p.z - zOffset) * invDx);
  }
};

/// Signed distance level set of a closed mesh (world units, negative inside), on the lattice
/// whose voxel centres are at integer multiples of @a voxelSize (world units), shifted up by
/// @a zOffset (world units; the layered simulation puts layer planes between voxel rows).
/// Wraps OpenVDB's meshToVolume. Progress stage: "voxelize".
/// \pre @a mesh is closed (validateMesh): an open surface has no inside.
/// \throw BadInput for a voxel size that is not positive; ResourceLimit when the part lies
/// more than 1e9 voxels from the origin; Cancelled when @a progress cancels.
openvdb::FloatGrid::Ptr voxelizeMesh(const TriangleMesh& mesh, double voxelSize,
                                     const BandWidths& band, const ProgressFn& progress = {},
                                     double zOffset = 0);

/// The part's level set on a box of voxels, for a tile of a part that is too big to voxelize
/// whole: the signed distance (world units, negative inside) of the closed @a mesh at every
/// voxel of @a region (voxel indices, inclusive) within @a band, on voxelizeMesh's lattice.
///
/// Distances come from meshToVolume (unsigned) over only the triangles within the band of
/// the box; the sign comes from ray parity along +z over all of the mesh's triangles in each
/// column (kernel::ColumnParity), so a tile that cuts the part has no wrong sign at the cut.
/// Voxels and leaf slots farther than the band hold -band.interior (inside) or
/// +band.exterior (outside) voxels, world units. Every value, active state and sign in
/// @a region is the same, bit for bit, as in any larger region's run, so tiles agree with the
/// whole part; the values match voxelizeMesh's within rounding (tests/volume/test_voxelize).
/// Outside @a region: background. Progress stage: "voxelize".
/// \pre @a mesh is closed (validateMesh).
/// 	hrow BadInput for a voxel size that is not positive; ResourceLimit when the part lies
/// more than 1e9 voxels from the origin; Cancelled when @a progress cancels.
openvdb::FloatGrid::Ptr voxelizeRegion(const TriangleMesh& mesh, double voxelSize,
                                       const BandWidths& band, const openvdb::CoordBBox& region,
                                       const ProgressFn& progress = {}, double zOffset = 0);

/// The voxels (inclusive index box) where @a mesh's level set with @a band has values: its
/// bounds on voxelizeMesh's lattice grown by the band, rounded out to whole leaves (8 voxels).
openvdb::CoordBBox levelSetBox(const TriangleMesh& mesh, double voxelSize, const BandWidths& band,
                               double zOffset = 0);

}  // namespace nuoffset
