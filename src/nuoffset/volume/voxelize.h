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

/// OpenVDB's meshToVolume with all its default steps (its own renormalization and band
/// trimming) on the same input and lattice as voxelizeMesh with no z offset: distances in
/// world units, negative inside. The reference the tests and the benchmark compare the
/// voxelizers with; it lives here so that they need not compile meshToVolume themselves.
/// \pre @a mesh is closed. \throw BadInput for a voxel size that is not positive.
openvdb::FloatGrid::Ptr voxelizeMeshWithOpenVdb(const TriangleMesh& mesh, double voxelSize,
                                                const BandWidths& band);

}  // namespace nuoffset
