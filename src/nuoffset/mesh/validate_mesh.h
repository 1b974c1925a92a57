/// @file validate_mesh.h
/// @brief Check that a mesh can be voxelized: closed, manifold, finite, with volume.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "nuoffset/mesh/triangle_mesh.h"

namespace nuoffset {

/// What validation found. Refusals throw; accepted defects are counted here.
struct MeshValidation {
  MeshTopology topology;
  size_t degenerateTriangles = 0;  ///< zero-area triangles (accepted)
  size_t selfIntersections = 0;    ///< intersecting non-adjacent triangle pairs (accepted)
  bool insideOut = false;          ///< negative signed volume (accepted; sign comes from topology)
  double volume = 0;               ///< |signed volume|, cubed mesh units
  std::vector<std::string> warnings;
};

/// Options for validateMesh.
struct ValidateOptions {
  bool countSelfIntersections = true;  ///< O(n log n) pass; can be switched off for speed
};

/// Validate @a mesh read from @a origin (named in messages).
///
/// Refused (throws BadInput): non-finite coordinates, boundary edges ("N boundary edges in K
/// holes"), non-manifold edges, no triangle with area, zero volume.
/// Accepted with a warning: inconsistent winding, inside-out orientation, zero-area
/// triangles, self-intersections; none of them changes the sign of the level set, which
/// meshToLevelSet derives from the closed surface, not from the winding.
MeshValidation validateMesh(const TriangleMesh& mesh, const std::string& origin,
                            const ValidateOptions& options = {});

/// Count intersecting pairs of triangles that share no vertex (grid-accelerated).
size_t countSelfIntersections(const TriangleMesh& mesh);

/// The crossing test's tolerance, in units in the last place of a float at the pair's
/// largest coordinate: a vertex that close to the other triangle's plane counts as on it, a
/// point that close to an edge's line as on the line, so that rounding to float STL does not
/// make touching neighbours cross. Written meshes and inputs are checked with
/// kCrossingUlps. A mesh still in double (untangling) is checked with
/// kUnroundedCrossingUlps, half as much: rounding moves a vertex at most about 2.6 ulps
/// against another triangle's plane, so a pair it finds touching does not cross once written.
constexpr double kCrossingUlps = 8;
constexpr double kUnroundedCrossingUlps = 4;

/// The intersecting pairs of triangles that share no vertex (triangle indices, lower first,
/// sorted), among all triangles or only those listed in @a among. Two triangles each on
/// one side of the other's plane only touch and are not counted.
std::vector<std::array<uint32_t, 2>> selfIntersectingPairs(
    const TriangleMesh& mesh, const std::vector<uint32_t>* among = nullptr,
    double roundingUlps = kCrossingUlps);

}  // namespace nuoffset
