// volumeToMesh lives here and only here.
#include "nuoffset/volume/extract.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <openvdb/tools/VolumeToMesh.h>

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "nuoffset/detail/trilinear.h"

namespace nuoffset {

namespace {

/// Trilinear value and gradient of a grid at an index-space point.
struct TrilinearField {
  openvdb::FloatGrid::ConstAccessor acc;
  double valueGrad(const openvdb::Vec3d& p, openvdb::Vec3d& g) {
    const openvdb::Coord ijk(int(std::floor(p.x())), int(std::floor(p.y())),
                             int(std::floor(p.z())));
    double c[2][2][2], d[3];
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j)
        for (int k = 0; k < 2; ++k) c[i][j][k] = acc.getValue(ijk.offsetBy(i, j, k));
    const double v =
        detail::trilinearValueGrad(c, p.x() - ijk.x(), p.y() - ijk.y(), p.z() - ijk.z(), d);
    g = openvdb::Vec3d(d[0], d[1], d[2]);
    return v;
  }
};

}  // namespace

TriangleMesh extractSurface(const openvdb::FloatGrid& grid, const ExtractOptions& options) {
  initializeOpenVdb();
  reportProgress(options.progress, "mesh", 0.0);
  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> tris;
  std::vector<openvdb::Vec4I> quads;
  openvdb::tools::volumeToMesh(grid, points, tris, quads, 0.0,
                               std::clamp(options.adaptivity, 0.0, 1.0),
                               /*relaxDisorientedTriangles=*/true);
  reportProgress(options.progress, "mesh", 0.6);
  const openvdb::math::Transform& xform = grid.transform();
  TriangleMesh out;
  out.vertices.resize(points.size());
  // Index-space vertices, projected onto the trilinear zero crossing in double precision.
  tbb::parallel_for(tbb::blocked_range<size_t>(0, points.size(), 4096),
                    [&](const tbb::blocked_range<size_t>& r) {
                      TrilinearField field{grid.getConstAccessor()};
                      for (size_t i = r.begin(); i != r.end(); ++i) {
                        openvdb::Vec3d p = xform.worldToIndex(openvdb::Vec3d(points[i]));
                        const openvdb::Vec3d p0 = p;
                        for (int s = 0; s < options.projectionSteps; ++s) {
                          openvdb::Vec3d g;
                          const double f = field.valueGrad(p, g);
                          const double gg = g.lengthSqr();
                          if (gg < 1e-6) break;
                          openvdb::Vec3d q = p - g * (f / gg);
                          if ((q - p0).length() > 0.75) break;  // stay near the mesher's vertex
                          p = q;
                        }
                        const openvdb::Vec3d w = xform.indexToWorld(p);
                        out.vertices[i] = {w.x(), w.y(), w.z()};
                      }
                    });
  // Projection may pull two vertices onto one point at a sharp crease; STL stores float32 and
  // readers weld equal coordinates, which would make the mesh non-manifold. Such vertices go
  // back to the mesher's own (distinct) positions.
  for (int pass = 0; pass < 3; ++pass) {
    struct Key {
      float x, y, z;
      uint32_t id;
    };
    std::vector<Key> keys(out.vertices.size());
    for (uint32_t i = 0; i < keys.size(); ++i) {
      const Vec3& v = out.vertices[i];
      keys[i] = {float(v.x), float(v.y), float(v.z), i};
    }
    tbb::parallel_sort(keys.begin(), keys.end(), [](const Key& a, const Key& b) {
      return a.x != b.x ? a.x < b.x : a.y != b.y ? a.y < b.y : a.z != b.z ? a.z < b.z : a.id < b.id;
    });
    size_t restored = 0;
    for (size_t i = 0; i + 1 < keys.size(); ++i) {
      const Key &a = keys[i], &b = keys[i + 1];
      if (a.x != b.x || a.y != b.y || a.z != b.z) continue;
      for (uint32_t id : {a.id, b.id}) {
        out.vertices[id] = {points[id].x(), points[id].y(), points[id].z()};
        ++restored;
      }
    }
    if (!restored) break;
  }
  std::vector<openvdb::Vec3s>().swap(points);  // the peak is the triangle list being filled
  out.triangles.reserve(tris.size() + 2 * quads.size());
  // OpenVDB winds its polygons clockwise seen from outside; reverse for STL's convention.
  for (const auto& t : tris) out.triangles.push_back({t[0], t[2], t[1]});
  for (const auto& q : quads) {
    const double d02 = length(out.vertices[q[0]] - out.vertices[q[2]]);
    const double d13 = length(out.vertices[q[1]] - out.vertices[q[3]]);
    if (d02 <= d13) {
      out.triangles.push_back({q[0], q[2], q[1]});
      out.triangles.push_back({q[0], q[3], q[2]});
    } else {
      out.triangles.push_back({q[0], q[3], q[1]});
      out.triangles.push_back({q[1], q[3], q[2]});
    }
  }
  reportProgress(options.progress, "mesh", 1.0);
  return out;
}

}  // namespace nuoffset
