/// @file extract.h
/// @brief Level set -> watertight, outward-oriented triangle mesh.
#pragma once

#include <optional>
#include <vector>

#include "nuoffset/geometry.h"
#include "nuoffset/mesh/triangle_mesh.h"
#include "nuoffset/progress.h"
#include "nuoffset/volume/level_set.h"
#include "nuoffset/volume/probe.h"
#include "nuoffset/volume/simplify_within_bound.h"

namespace nuoffset {

/// Options of extractSurface.
struct ExtractOptions {
  /// OpenVDB volumeToMesh adaptivity in [0, 1]: cells merge where the surface's normals agree
  /// within 1 - adaptivity (cosine). With maxDeviation > 0 it is the starting value. With
  /// untangle, the cells of triangles that cross another (as written) are meshed again
  /// without merging, up to kMaxCrossingRefinements times, and what crosses after that is
  /// untangled in place.
  double adaptivity = 0.0;
  /// World units; > 0 bounds the mesh: every triangle whose sampled distance to the zero set
  /// (measureMeshDeviation, with the normals if given) exceeds it is split where it is, when
  /// few are (kMaxSplitShare), or else meshed again without merging around its vertices, up
  /// to kMaxRefinements times. 0: adaptivity as given.
  double maxDeviation = 0.0;
  /// Hermite normals of the grid (erodeByCureShape / dilateByCureShape): vertices in
  /// sharp-feature cells go to their cell's quadratic-error point, on the edge or corner,
  /// instead of the mean of the crossings, which bevels it. Null: no sharp features.
  const openvdb::Vec3SGrid* normals = nullptr;
  /// Check the mesh for crossing triangles where a fold can be (near a vertex placed more
  /// than 0.1 voxel from the mesher's own point) and move the vertices of crossing triangles
  /// back step by step (a sharp vertex halfway to its projection, then to it, a projected one
  /// to the mesher's own point), rechecking what their boxes meet, until none cross or eight
  /// passes are done.
  bool untangle = false;
  /// World-space boxes whose vertices stay at the mesher's (projected) point: a tile's
  /// seams, where the neighbouring tile places the same vertices and both copies must stay
  /// bit-identical. A vertex whose mesher point lies in one gets no quadratic-error point
  /// (so untangling never needs to move it back), and untangling leaves every vertex that
  /// lies in one before untangling where it is.
  /// \pre each reaches farther from its seam than a triangle's vertices lie from its
  /// centroid, so that an edge with no end in one belongs to triangles of one tile only.
  /// Empty: none.
  std::vector<Box3> pinned;
  /// The writer's scale from world units to the file's (STL, 3MF): untangling tests
  /// crossings on the points as the float file will store them, times this and rounded.
  double writtenScale = 1.0;
  /// World-space box (ExtractStats counts only vertices v with countedIn.containsHalfOpen(v),
  /// judged where the mesher put them): a tile's own columns, so that tiles whose rings
  /// overlap count each vertex once. Only the triangles whose centroids lie in it (those the
  /// tile writes, as ownedTriangles judges) steer the refinement: the bound's split and
  /// meshing again, and the crossings'. Unset: every vertex and triangle.
  std::optional<Box3> countedIn;
  /// Newton steps moving each other vertex onto the zero of the trilinear field (removes the
  /// mesher's inward bias on curved surfaces; planar faces are unaffected). 0 disables.
  int projectionSteps = 3;
  /// With maxDeviation > 0 (and adaptivity > 0): simplify the bounded mesh (simplifyMesh,
  /// with 0.8 of the bound, less each triangle's measured deviation), and keep the result
  /// when no triangle crosses another as written and its measured deviation is within the
  /// bound (or within the mesher's own maximum, where refinement left it beyond); else the
  /// mesher's triangles around what failed are frozen for the next attempt, up to
  /// kMaxSimplifyAttempts. Vertices in
  /// @ref pinned stay and are not collapsed onto. Tiles simplify their owned triangles
  /// instead (simplifyWithinBound).
  bool simplify = false;
  /// Voxels whose cells never merge (with adaptivity > 0), besides the sharp features': a
  /// tile's seams, so that both sides mesh them alike. Null: none.
  const openvdb::BoolTree* unmerged = nullptr;
  ProgressFn progress;  ///< stage "mesh"
};

/// How many times extractSurface meshes again to meet ExtractOptions::maxDeviation.
constexpr int kMaxRefinements = 1;
/// With at most this share of its triangles beyond the bound (and none crossing another; in a
/// tile, of the triangles it writes, ExtractOptions::countedIn),
/// extractSurface splits them where they are (up to kernel::kSplitRounds times) instead of
/// meshing again; it meshes again if any is left beyond or a split one crosses another.
constexpr double kMaxSplitShare = 0.05;
/// How many times it meshes again, at most, to split merged cells whose triangles cross
/// (a split can make a new crossing next to the old one).
constexpr int kMaxCrossingRefinements = 3;

/// What extractSurface did. The vertex counters count ExtractOptions::countedIn's vertices.
struct ExtractStats {
  /// Placed at a quadratic-error point (and left there, or halfway back to the projection
  /// by untangling).
  size_t sharpVertices = 0;
  /// Moved all the way back from their quadratic-error point because a triangle around them
  /// crossed another.
  size_t untangledVertices = 0;
  /// Moved back to the mesher's own point (unprojected) for the same reason.
  size_t unprojectedVertices = 0;
  /// Triangles checked for crossings: those within two rings of a vertex placed more than
  /// a tenth of a voxel from the mesher's own point (a fold needs one).
  size_t foldTriangles = 0;
  /// Crossing triangle pairs found among them before untangling, and left after it (pinned
  /// vertices, or folds the mesher's own points keep).
  size_t crossingPairsFound = 0;
  size_t crossingPairsLeft = 0;
  /// Triangles that crossed another as written (with untangle and adaptivity > 0), over all
  /// meshings: their cells were meshed again without merging or, single already (or with no
  /// meshing left), their vertices untangled in place.
  size_t crossingTriangles = 0;
  /// Quads of crossing triangles whose other diagonal undid the crossing (untangling left
  /// them, the mesher's own points crossing).
  size_t flippedQuads = 0;
  int meshings = 0;  ///< 1 + refinements
  /// Voxels kept from merging: sharp-feature voxels and the cells of triangles beyond the
  /// bound or crossing another.
  size_t refinedCells = 0;
  /// Edges split at their midpoints to bring triangles within the bound without meshing
  /// again (kMaxSplitShare; in a tile, ExtractOptions::countedIn's midpoints, none within a
  /// voxel of its seams).
  size_t splitEdges = 0;
  SimplifyReport simplification;
  /// Wall time of each phase, summed over the meshings (and over tiles, addPhases): "features",
  /// "volume_to_mesh", "place", "untangle", "crossings", "measure", "split", "simplify" (its own
  /// measures included).
  std::vector<StageTiming> phases;
  /// The final mesh's distance to the zero set (only with maxDeviation > 0).
  std::optional<MeshDeviation> deviation;
};

/// Add each of @a laps to @a total's entry of the same name (appended if new).
void addPhases(std::vector<StageTiming>& total, const std::vector<StageTiming>& laps);

/// The adaptivity whose merged cells stay within @a maxDeviationVoxels (voxels) of a smooth
/// surface: a region of L <= 8 voxels merges when its normals agree within angle theta,
/// 1 - cos theta ~ theta^2 / 2, and its chord's sagitta is L^2 / (8 R) with R = L / theta, so
/// theta <= 8 D / L gives adaptivity 32 D^2 / L^2, at L = 8: D^2 / 2 (capped at 1).
double adaptivityForDeviation(double maxDeviationVoxels);

/// Mesh the zero iso-surface of @a grid (world units). Quads are split into triangles along
/// their shorter diagonal, and the winding is made outward (counter-clockwise seen from
/// outside, as STL wants; OpenVDB's own winding is the reverse).
TriangleMesh extractSurface(const openvdb::FloatGrid& grid, const ExtractOptions& options = {},
                            ExtractStats* stats = nullptr);

}  // namespace nuoffset
