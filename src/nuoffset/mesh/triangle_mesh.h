/// @file triangle_mesh.h
/// @brief An indexed triangle mesh (the library's mesh exchange type) and its measures.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "nuoffset/geometry.h"

namespace nuoffset {

/// An indexed triangle mesh. Coordinates in world units of whoever owns it.
/// Outward orientation = counter-clockwise seen from outside (STL convention).
struct TriangleMesh {
  std::vector<Vec3> vertices;
  std::vector<std::array<uint32_t, 3>> triangles;

  Box3 bounds() const;
  /// Signed volume (positive for an outward-oriented closed mesh), cubed units.
  double signedVolume() const;
  /// Total triangle area, squared units.
  double area() const;
  /// Apply x -> s * x to every vertex.
  void scale(double s);
  /// Reverse the winding of every triangle.
  void flip();
};

/// Edge-topology summary of a triangle mesh (vertices compared by index).
struct MeshTopology {
  size_t boundaryEdges = 0;     ///< edges used by exactly one triangle
  size_t holes = 0;             ///< loops (connected components) of boundary edges
  size_t nonManifoldEdges = 0;  ///< edges used by more than two triangles
  size_t misorientedEdges = 0;  ///< two-triangle edges traversed the same way by both
  size_t components = 0;        ///< edge-connected shells
  bool closedManifold() const { return boundaryEdges == 0 && nonManifoldEdges == 0; }
};

/// Count boundary, non-manifold and misoriented edges, holes and shells.
MeshTopology analyzeTopology(const TriangleMesh& mesh);

/// Merge vertices with bitwise-equal coordinates; returns the number removed.
size_t weldExactDuplicates(TriangleMesh& mesh);

}  // namespace nuoffset
