/// @file split_beyond_bound.h
/// @brief (internal, volume/) The bounded mesher's local refinement: the triangles beyond the
/// bound split at their edges' midpoints, moved onto the zero crossing, instead of meshing
/// the whole grid again. Used by volume/extract. OpenVDB core only.
#pragma once

#include <openvdb/openvdb.h>

#include <cstdint>
#include <optional>
#include <vector>

#include "nuoffset/mesh/triangle_mesh.h"

namespace nuoffset::kernel {

/// Rounds of splitBeyondBound at most (each halves the edges of what is still beyond).
constexpr int kSplitRounds = 3;

/// Passes of splitBeyondBound's unfolding at most (SplitContext::writtenScale): a midpoint
/// takes two to reach its edge's middle.
constexpr int kUnfoldPasses = 8;

/// What splitBeyondBound did.
struct SplitStats {
  size_t edges = 0;   ///< edges split (vertices added)
  int rounds = 0;     ///< rounds run
  size_t beyond = 0;  ///< triangles left beyond the bound (off the sharp features)
  /// With SplitContext::writtenScale: midpoints moved back toward their edges' middles
  /// because a piece around them crossed another triangle (of them, those left halfway), and
  /// the pieces that still cross one.
  size_t unfolded = 0;
  size_t halfway = 0;
  size_t crossingPieces = 0;
};

/// Where the bound is measured, and how a midpoint is placed.
struct SplitContext {
  const openvdb::FloatGrid* grid = nullptr;
  /// World units: the bound (ExtractOptions::maxDeviation).
  double maxDeviation = 0;
  /// Newton steps that move a midpoint onto the trilinear zero crossing (projectOntoZero).
  int projectionSteps = 3;
  /// The measure's masks (measureMeshDeviation): normals, near-feature and kinked voxels.
  const openvdb::Vec3SGrid* normals = nullptr;
  const openvdb::BoolTree* nearFeatures = nullptr;
  const openvdb::BoolTree* kinks = nullptr;
  /// World box (half-open, as ExtractOptions::countedIn judges): only edges whose every
  /// triangle has all its corners in it are split, and a midpoint that the projection would
  /// move out of it stays at the edge's middle. So every piece lies in it, and no triangle
  /// with a corner outside changes: a tile's own columns, a voxel in from its seams, whose
  /// triangles no neighbouring tile writes. Unset: every edge of a triangle beyond.
  std::optional<Box3> within;
  /// Set: the pieces are checked for crossings as the writer stores the mesh
  /// (crossingTriangles with this scale). A midpoint of a piece that crosses another triangle
  /// moves halfway back to its edge's middle, where half its sag is left, then all the way,
  /// where its pieces lie in the plane of the triangle they split (one whose midpoint is there
  /// already: its edge's midpoints, up the rounds), and its pieces are measured again, until
  /// none crosses or kUnfoldPasses passes. The mesh as
  /// split from a mesh with no crossing had one on fertility at 0.002 in, in a tile, which
  /// undid the whole split (26 triangles left at up to 0.166 voxel). Unset: no check.
  std::optional<double> writtenScale;
};

/// Split the edges of the triangles @a beyond of @a mesh (sorted indices), those
/// SplitContext::within allows, at their midpoints,
/// each moved onto the grid's zero crossing, every triangle on a split edge into 2, 3 or 4
/// with its orientation (an edge's triangles all split it alike, so the mesh stays closed and
/// manifold where it was); measure the new triangles and split those still beyond the bound,
/// unless every corner's cell lies at a sharp feature or next to one (cellNearFeature), up to
/// kSplitRounds times; then unfold the pieces that cross (SplitContext::writtenScale).
/// @a perTriangle (world units, one per triangle) is kept in step: the new triangles get
/// their measured deviation. Triangles keep their order, each replaced in place by its
/// pieces; new vertices are appended.
SplitStats splitBeyondBound(TriangleMesh& mesh, std::vector<float>& perTriangle,
                            std::vector<uint32_t> beyond, const SplitContext& context);

}  // namespace nuoffset::kernel
