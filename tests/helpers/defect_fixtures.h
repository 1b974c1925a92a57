// Meshes with the defects a level-set mesher leaves, built by hand for the repair tests.
#pragma once

#include <array>
#include <cstdint>

#include "nuoffset/mesh/primitives.h"
#include "nuoffset/mesh/triangle_mesh.h"

namespace checks {

/// A unit box centred at the origin whose first triangle's edge (a, b) carries a midpoint m
/// on one side: that triangle (a, b, c) becomes (a, m, c) + (m, b, c), and the zero-area cap
/// (a, b, m) closes the mesh. 14 triangles, volume 1, one zero-area triangle.
inline nuoffset::TriangleMesh boxWithZeroAreaCap() {
  nuoffset::TriangleMesh m = nuoffset::makeBox({0, 0, 0}, {1, 1, 1});
  const auto t1 = m.triangles[0];
  const uint32_t a = t1[0], b = t1[1], c = t1[2];
  const uint32_t mid = uint32_t(m.vertices.size());
  m.vertices.push_back((m.vertices[a] + m.vertices[b]) * 0.5);
  m.triangles[0] = {a, mid, c};
  m.triangles.push_back({mid, b, c});
  m.triangles.push_back({a, b, mid});
  return m;
}

/// A unit box centred at the origin whose first triangle (a, b, c) has a row of points on its
/// edge (a, b), as --sharp-features leaves on a concave edge's line: M at 0.3 of the way,
/// moved @a height (mesh units) off the line in the face's plane, away from c, and Q on the
/// segment (M, b) a seventh of the way. Between (a, b, c) and the box's triangle (b, a, e)
/// beyond the edge lie the sliver (b, a, M) (twice its area @a height * |ab|) and the cap
/// (M, Q, b) (zero-area), and (b, a, e) is a fan from e over a, M, Q, b. Choose @a height so
/// that the sliver is not zero-area but a seventh of it is: splitting the sliver at Q then
/// makes a new zero-area cap whose split restores the old pair (the Menger sponge at 2 in,
/// 0.005 in, 30 degrees, --sharp-features --max-deviation: 2 left, the file refused).
/// Closed, manifold and oriented; volume 1 up to the sliver.
inline nuoffset::TriangleMesh boxWithCapOnASliver(double height) {
  using nuoffset::Vec3;
  nuoffset::TriangleMesh m = nuoffset::makeBox({0, 0, 0}, {1, 1, 1});
  const auto g = m.triangles[0];
  const uint32_t a = g[0], b = g[1], c = g[2];
  size_t beyond = 0;  // the triangle (b, a, e)
  uint32_t e = 0;
  for (size_t i = 1; i < m.triangles.size(); ++i)
    for (int k = 0; k < 3; ++k)
      if (m.triangles[i][k] == b && m.triangles[i][(k + 1) % 3] == a)
        beyond = i, e = m.triangles[i][(k + 2) % 3];
  const Vec3 pa = m.vertices[a], pb = m.vertices[b], ab = pb - pa;
  Vec3 w = m.vertices[c] - pa;
  w = w - ab * (nuoffset::dot(w, ab) / nuoffset::dot(ab, ab));
  w = w / nuoffset::length(w);
  const Vec3 pm = pa + ab * 0.3 - w * height;
  const uint32_t mid = uint32_t(m.vertices.size()), q = mid + 1;
  m.vertices.push_back(pm);
  m.vertices.push_back(pm + (pb - pm) / 7.0);
  m.triangles[beyond] = {mid, a, e};
  m.triangles.push_back({q, mid, e});
  m.triangles.push_back({b, q, e});
  m.triangles.push_back({b, a, mid});
  m.triangles.push_back({mid, q, b});
  return m;
}

/// A unit box centred at the origin whose first triangle (p, q, r) is fanned from its inner
/// point c = (p + q) / 4 + r / 2 into (p, q, c), (q, r, c) and (r, p, c), the last folded:
/// its corner r runs on through c to the tip b, @a beyond of the way from r to c further on,
/// and back (with a power of two for @a beyond, every point is exact in float). The fold is
/// the neighbour (b, r, p), the zero-area cap (r, b, c) (c lies on the segment rb) and the fin
/// (p, c, b) over the neighbour, and b's whole fan is these three: the pocket volumeToMesh left
/// on fandisk in tiles at 0.002 in. Splitting the neighbour at c would make (b, c, p), the
/// fin's mirror image. 16 triangles, closed, manifold and oriented, volume 1.
inline nuoffset::TriangleMesh boxWithFoldedCap(double beyond) {
  nuoffset::TriangleMesh m = nuoffset::makeBox({0, 0, 0}, {1, 1, 1});
  const auto t = m.triangles[0];
  const uint32_t p = t[0], q = t[1], r = t[2];
  const uint32_t c = uint32_t(m.vertices.size()), b = c + 1;
  const auto pc = (m.vertices[p] + m.vertices[q]) * 0.25 + m.vertices[r] * 0.5;
  m.vertices.push_back(pc);
  m.vertices.push_back(pc + (pc - m.vertices[r]) * beyond);
  m.triangles[0] = {p, q, c};
  m.triangles.push_back({q, r, c});
  m.triangles.push_back({b, r, p});
  m.triangles.push_back({r, b, c});
  m.triangles.push_back({p, c, b});
  return m;
}

/// A unit box centred at the origin whose first triangle (a, b, c) holds, around its
/// centroid g, @a rings nested triangles similar to it, the k-th (k = 1 .. rings, inmost
/// last) scaled by @a size * (rings + 1 - k) about g, joined ring to ring by quadrilaterals
/// of two triangles and closed by the inmost one. With @a size below 1e-6 (the box's
/// zero-area tolerance is 3e-12 for twice the area) but above float's precision there
/// (3e-8: an STL writer's rounding would weld the rings), every triangle inside the first ring is
/// zero-area: 3 * 2 * (rings - 1) + 1 of them, a cluster like the one volumeToMesh left on
/// 3dbenchy_gunwale. Volume 1; closed, manifold and oriented.
inline nuoffset::TriangleMesh boxWithTinyTriangles(int rings, double size) {
  using nuoffset::Vec3;
  nuoffset::TriangleMesh m = nuoffset::makeBox({0, 0, 0}, {1, 1, 1});
  const auto t = m.triangles[0];
  const Vec3 g = (m.vertices[t[0]] + m.vertices[t[1]] + m.vertices[t[2]]) / 3.0;
  std::array<uint32_t, 3> outer = t;
  m.triangles.erase(m.triangles.begin());
  for (int k = 1; k <= rings; ++k) {
    const double s = size * (rings + 1 - k);
    std::array<uint32_t, 3> inner;
    for (int i = 0; i < 3; ++i) {
      inner[i] = uint32_t(m.vertices.size());
      m.vertices.push_back(g + (m.vertices[t[i]] - g) * s);
    }
    for (int i = 0; i < 3; ++i) {
      const uint32_t u = outer[i], v = outer[(i + 1) % 3];
      const uint32_t u2 = inner[i], v2 = inner[(i + 1) % 3];
      m.triangles.push_back({u, v, v2});
      m.triangles.push_back({u, v2, u2});
    }
    outer = inner;
  }
  m.triangles.push_back(outer);
  return m;
}

}  // namespace checks
