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

/// The crossing test's tolerances, in units in the last place of a float at the pair's
/// largest coordinate. Two triangles cross when each has vertices farther than acrossUlps
/// on both sides of the other's plane and the segments where they meet the planes overlap
/// on one line by more than that; or when one lies within coplanarUlps of the other's plane
/// and their edges cross in it. Written meshes and inputs: kWrittenCrossing, so that
/// rounding to float STL does not make touching neighbours cross. A mesh still in double
/// (untangling): kUnroundedCrossing, wider on both counts, because rounding moves a vertex at
/// most about 2.6 ulps against another triangle's plane: what the written test finds, this
/// one finds first.
struct CrossingTolerance {
  double acrossUlps = 8;
  double coplanarUlps = 8;
};
constexpr CrossingTolerance kWrittenCrossing{8, 8};
constexpr CrossingTolerance kUnroundedCrossing{4, 12};

/// The bounding box of triangle @a t of @a mesh as selfIntersectingPairs tests it: grown on
/// every side by the larger of @a tolerance's two, in ulps at the box's largest coordinate,
/// so that a pair within the tolerance of touching is tested.
Box3 crossingTestBox(const TriangleMesh& mesh, uint32_t t, const CrossingTolerance& tolerance);

/// The intersecting pairs of triangles that share no vertex (triangle indices, lower first,
/// sorted), among all triangles or only those listed in @a among (CrossingTolerance). Two
/// triangles each on one side of the other's plane only touch and are not counted.
std::vector<std::array<uint32_t, 2>> selfIntersectingPairs(
    const TriangleMesh& mesh, const std::vector<uint32_t>* among = nullptr,
    const CrossingTolerance& tolerance = kWrittenCrossing);

}  // namespace nuoffset
