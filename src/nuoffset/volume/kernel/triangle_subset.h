/// @file triangle_subset.h
/// @brief (internal, volume/) The tile voxelizer's view of a mesh: the triangles near a box,
/// in index space, and those triangles clipped to the box for meshToVolume.
#pragma once

#include <openvdb/openvdb.h>

#include <cstdint>
#include <vector>

#include "nuoffset/mesh/triangle_mesh.h"

namespace nuoffset::kernel {

/// The triangles of a mesh whose index-space bounds reach a box, in the mesh's order, as
/// meshToVolume reads them (the same points as IndexSpaceMesh).
struct IndexSpaceSubset {
  const TriangleMesh& mesh;
  const std::vector<uint32_t>& triangles;
  double invDx;
  double zOffset;
  size_t polygonCount() const { return triangles.size(); }
  size_t pointCount() const { return mesh.vertices.size(); }
  size_t vertexCount(size_t) const { return 3; }
  void getIndexSpacePoint(size_t n, size_t v, openvdb::Vec3d& pos) const {
    const Vec3& p = mesh.vertices[mesh.triangles[triangles[n]][v]];
    pos = openvdb::Vec3d(p.x * invDx, p.y * invDx, (p.z - zOffset) * invDx);
  }
};

/// The triangles of an IndexSpaceSubset clipped to an XY box (index space), fanned into
/// triangles, each remembering its subset triangle: what meshToVolume voxelizes for a tile.
class ClippedPieces {
 public:
  /// @a subset's triangles clipped to the XY range of @a box (index space).
  ClippedPieces(const IndexSpaceSubset& subset, const openvdb::BBoxd& box);
  // meshToVolume's adapter.
  size_t polygonCount() const { return owner_.size(); }
  size_t pointCount() const { return points_.size(); }
  size_t vertexCount(size_t) const { return 3; }
  void getIndexSpacePoint(size_t n, size_t v, openvdb::Vec3d& pos) const {
    pos = points_[3 * n + v];
  }
  /// Turn meshToVolume's piece indices in @a index into subset triangle indices.
  void toSubsetIndices(openvdb::Int32Tree& index) const {
    for (auto it = index.beginValueOn(); it; ++it)
      if (*it >= 0 && size_t(*it) < owner_.size()) it.setValue(owner_[size_t(*it)]);
  }

 private:
  /// Sutherland-Hodgman: the part of @a poly with side * (p[axis] - at) >= 0.
  static std::vector<openvdb::Vec3d> clipPolygon(const std::vector<openvdb::Vec3d>& poly, int axis,
                                                 double at, int side);

  std::vector<openvdb::Vec3d> points_;
  std::vector<int32_t> owner_;
};

/// The triangles (indices into @a mesh, increasing) whose index-space bounds come within
/// @a margin voxels of @a box.
std::vector<uint32_t> trianglesNear(const TriangleMesh& mesh, double invDx, double zOffset,
                                    const openvdb::CoordBBox& box, double margin);

}  // namespace nuoffset::kernel
