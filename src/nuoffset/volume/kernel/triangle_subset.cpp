#include "nuoffset/volume/kernel/triangle_subset.h"

#include <algorithm>

namespace nuoffset::kernel {

ClippedPieces::ClippedPieces(const IndexSpaceSubset& subset, const openvdb::BBoxd& box) {
  for (size_t t = 0; t < subset.polygonCount(); ++t) {
    std::vector<openvdb::Vec3d> poly(3);
    for (size_t k = 0; k < 3; ++k) subset.getIndexSpacePoint(t, k, poly[k]);
    for (int axis = 0; axis < 2 && !poly.empty(); ++axis) {
      poly = clipPolygon(poly, axis, box.min()[axis], +1);
      poly = clipPolygon(poly, axis, box.max()[axis], -1);
    }
    for (size_t k = 1; k + 1 < poly.size(); ++k) {
      points_.push_back(poly[0]);
      points_.push_back(poly[k]);
      points_.push_back(poly[k + 1]);
      owner_.push_back(int32_t(t));
    }
  }
}

std::vector<openvdb::Vec3d> ClippedPieces::clipPolygon(const std::vector<openvdb::Vec3d>& poly,
                                                       int axis, double at, int side) {
  std::vector<openvdb::Vec3d> out;
  for (size_t i = 0; i < poly.size(); ++i) {
    const openvdb::Vec3d& a = poly[i];
    const openvdb::Vec3d& b = poly[(i + 1) % poly.size()];
    const double da = side * (a[axis] - at), db = side * (b[axis] - at);
    if (da >= 0) out.push_back(a);
    if ((da >= 0) != (db >= 0)) out.push_back(a + (b - a) * (da / (da - db)));
  }
  return out;
}

std::vector<uint32_t> trianglesNear(const TriangleMesh& mesh, double invDx, double zOffset,
                                    const openvdb::CoordBBox& box, double margin) {
  const double lo[3] = {box.min().x() - margin, box.min().y() - margin, box.min().z() - margin};
  const double hi[3] = {box.max().x() + margin, box.max().y() + margin, box.max().z() + margin};
  std::vector<uint32_t> out;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    bool overlaps = true;
    for (int a = 0; a < 3 && overlaps; ++a) {
      double mn = 1e300, mx = -1e300;
      for (int v = 0; v < 3; ++v) {
        const Vec3& p = mesh.vertices[mesh.triangles[t][v]];
        const double c = a == 0 ? p.x * invDx : a == 1 ? p.y * invDx : (p.z - zOffset) * invDx;
        mn = std::min(mn, c);
        mx = std::max(mx, c);
      }
      overlaps = mx >= lo[a] && mn <= hi[a];
    }
    if (overlaps) out.push_back(uint32_t(t));
  }
  return out;
}

}  // namespace nuoffset::kernel
