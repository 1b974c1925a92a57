// Meshes with the defects a level-set mesher leaves, built by hand for the repair tests.
#pragma once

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

}  // namespace checks
