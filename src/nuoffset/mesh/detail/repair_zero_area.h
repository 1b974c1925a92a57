/// @file repair_zero_area.h
/// @brief (Private.) What the phases of repairMesh share, and its zero-area phase
/// (repair_zero_area.cpp).
#pragma once

#include <array>
#include <cstdint>
#include <numeric>
#include <vector>

#include "nuoffset/mesh/repair_mesh.h"
#include "nuoffset/mesh/triangle_mesh.h"

namespace nuoffset::detail {

/// The triangles around every vertex: corners (triangle * 3 + k) in CSR form.
struct VertexCorners {
  std::vector<uint32_t> offset;  ///< corners of vertex v: corner[offset[v] .. offset[v + 1])
  std::vector<uint32_t> corner;

  explicit VertexCorners(const TriangleMesh& m) {
    offset.assign(m.vertices.size() + 1, 0);
    for (const auto& t : m.triangles)
      for (uint32_t v : t) ++offset[v + 1];
    std::partial_sum(offset.begin(), offset.end(), offset.begin());
    corner.resize(m.triangles.size() * 3);
    std::vector<uint32_t> fill(offset.begin(), offset.end() - 1);
    for (uint32_t t = 0; t < m.triangles.size(); ++t)
      for (uint32_t k = 0; k < 3; ++k) corner[fill[m.triangles[t][k]]++] = t * 3 + k;
  }
};

/// Whether triangle @a t is examined: always, or in a window when it is ready (no open
/// vertex, one settling).
inline bool examined(const std::vector<VertexState>* state, const std::array<uint32_t, 3>& t) {
  if (!state) return true;
  bool any = false;
  for (uint32_t v : t) {
    if ((*state)[v] == VertexState::open) return false;
    any |= (*state)[v] == VertexState::settling;
  }
  return any;
}

/// Twice the area of triangle @a t of @a m (mesh units^2).
inline double doubleArea(const TriangleMesh& m, const std::array<uint32_t, 3>& t) {
  return length(cross(m.vertices[t[1]] - m.vertices[t[0]], m.vertices[t[2]] - m.vertices[t[0]]));
}

/// Drop zero-area triangles (see repairMesh), in up to 16 passes; any left are counted later.
/// With @a state, only ready triangles (see examined), and no settled vertex is merged away.
void removeZeroAreaTriangles(TriangleMesh& m, MeshRepair& rep, double tol,
                             const std::vector<VertexState>* state = nullptr);

}  // namespace nuoffset::detail
