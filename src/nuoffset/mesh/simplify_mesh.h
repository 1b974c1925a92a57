/// @file simplify_mesh.h
/// @brief Error-bounded simplification of a mesher's output by half-edge collapses that keep
/// every remaining vertex where it was (no point is moved, so a sharp vertex stays sharp).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "nuoffset/mesh/triangle_mesh.h"

namespace nuoffset {

/// Options of simplifyMesh. Lengths in the mesh's units (world).
struct SimplifyOptions {
  /// > 0: a collapse of u onto w is allowed while the largest starting error of the triangles
  /// around u (the caller's, say their measured distance to a level set's zero set) plus the
  /// error it adds stays within this. The error added is the largest of: u's distance to the
  /// triangles that replace its fan; w's quadric error (its root-mean-square distance,
  /// weighted by area, to the planes of every original triangle that u and w, and the
  /// vertices they took before, were corners of); and each new triangle's centroid's
  /// quadric error against the planes of the original surface that triangle covers. These
  /// are root-mean-square figures, not a bound on the distance between the new surface and
  /// the old: a caller that needs one measures the result.
  double maxError = 0;
  /// A collapse is refused if it turns a triangle's normal by more than this (cosine of the
  /// angle between the triangle before and after; 0.9: about 26 degrees).
  double minNormalCosine = 0.9;
  /// A collapse is refused if it leaves a triangle whose twice area over its longest edge
  /// squared is below this (0.01: its smallest angle below about half a degree).
  double minQuality = 0.01;
  /// A collapse is refused if the kept vertex would have more triangles than this.
  size_t maxValence = 24;
  /// Passes over the vertices at most (a pass tries each vertex once).
  int maxPasses = 32;
  /// Null, or one flag per vertex: a flagged vertex is neither removed nor collapsed onto.
  const std::vector<uint8_t>* frozen = nullptr;
};

/// What simplifyMesh did.
struct SimplifyStats {
  size_t collapses = 0;  ///< vertices removed
  int passes = 0;
};

/// Remove vertices of @a mesh by collapsing each onto a neighbour, in passes over the
/// vertices in index order (so the result depends on the mesh alone), while every triangle's
/// accumulated error stays within @a options.maxError, no triangle turns or degenerates, and
/// the surface keeps its topology. Only vertices whose triangles form one closed fan of
/// two-triangle edges are removed; the kept vertex's may also be an open fan (a boundary:
/// a tile's seam, whose vertices then all stay, as do its edges). Non-manifold places are
/// left as they are, for repairMesh.
/// \pre @a triangleError is empty (all 0) or has one entry per triangle, in mesh units.
/// \return the simplified mesh: a subset of the vertices (in their order; @a source, if
///         given, gets each one's index in @a mesh) and triangles oriented as their originals.
TriangleMesh simplifyMesh(const TriangleMesh& mesh, const std::vector<float>& triangleError,
                          const SimplifyOptions& options, SimplifyStats* stats = nullptr,
                          std::vector<uint32_t>* source = nullptr);

}  // namespace nuoffset
