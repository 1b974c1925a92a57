/// @file repair_mesh.h
/// @brief Find what makes a mesh unfit for a slicer, and repair what a level-set mesher
/// leaves (pinched vertices and edges, zero-area triangles) without moving its geometry.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "nuoffset/errors.h"
#include "nuoffset/mesh/triangle_mesh.h"

namespace nuoffset {

/// The defects a slicer rejects a mesh for. A closed, oriented 2-manifold has none.
struct MeshDefects {
  size_t boundaryEdges = 0;        ///< edges used by exactly one triangle
  size_t nonManifoldEdges = 0;     ///< edges used by more than two triangles
  size_t misorientedEdges = 0;     ///< two-triangle edges traversed the same way by both
  size_t nonManifoldVertices = 0;  ///< vertices whose triangles form more than one fan
  size_t zeroAreaTriangles = 0;    ///< area below 1e-12 * (bounding-box diagonal)^2
  size_t selfIntersections = 0;    ///< intersecting triangle pairs that share no vertex
  bool selfIntersectionsCounted = false;

  /// A defect of the surface's topology: what makes a slicer refuse the file (zero-area
  /// triangles and self-intersections are counted apart).
  bool topological() const {
    return boundaryEdges || nonManifoldEdges || misorientedEdges || nonManifoldVertices;
  }
  /// What repairMesh acts on: topological defects and zero-area triangles.
  bool repairable() const { return topological() || zeroAreaTriangles; }
  bool any() const { return repairable() || selfIntersections; }
  /// "8 non-manifold edges, 10 zero-area triangles", or "no defects".
  std::string describe() const;
};

/// Count @a mesh's defects; self-intersections only with @a countSelfIntersections (an
/// O(n log n) pass over all triangles).
MeshDefects findDefects(const TriangleMesh& mesh, bool countSelfIntersections = true);

/// How far (voxels) the STL writers move the copies of a pinched vertex apart, each into its
/// own sheet, so that they stay distinct in a float STL file: far below a toolpath's accuracy
/// (faces within 0.1 voxel).
constexpr double kSheetSeparationVoxels = 0.01;

/// What repairMesh found and did.
struct MeshRepair {
  MeshDefects before, after;
  size_t removedTriangles = 0;  ///< zero-area triangles dropped
  size_t splitTriangles = 0;    ///< neighbours split at a zero-area triangle's middle vertex
  size_t mergedVertices = 0;    ///< coincident vertices of zero-length edges merged
  size_t collapsedEdges = 0;    ///< short edges of tiny triangles and needles collapsed
  size_t splitVertices = 0;     ///< copies made so that each sheet keeps its own vertex
  /// Triangles in the file, as written (writeValidStl, ValidStlStream::finish; repairMesh
  /// leaves it 0).
  size_t writtenTriangles = 0;
};

/// Repair @a mesh in place, moving no point of its surface by more than sqrt(tol) (tol =
/// zeroAreaTolerance of its bounds: 1e-6 of the bounds' diagonal) or the sheet separation:
/// - drop zero-area triangles: one with a repeated or coincident vertex is removed (its
///   coincident vertices merged); a tiny one or a needle, whose shortest edge is at most
///   sqrt(tol) long, is removed with its neighbour across that edge, the edge collapsed onto
///   one end (where the surface stays a 2-manifold and no triangle turns over); a cap, whose
///   edges are all longer (its height is then below sqrt(tol)), is removed after its
///   neighbour across the long edge is split at the middle vertex; a piece of that split
///   which is the mirror image of a triangle already there (a fin folded back over the
///   neighbour) is removed with that triangle;
/// - split pinched vertices and edges: where sheets touch at a vertex or along an edge, each
///   sheet gets its own copy of the vertex (the triangles around a non-manifold edge are
///   paired across the solid's wedges, by angle around the edge). A format with vertex
///   indices (3MF) keeps the copies coincident (@a separation 0); STL has none, and a reader
///   welds equal coordinates, so for STL each copy moves @a separation (mesh units; at most a
///   quarter of the way) toward the centroid of its own fan: the sheets part by that much.
/// \pre @a mesh is the closed, outward-oriented surface of a solid up to these defects.
/// \return the defects before and after (self-intersections counted with
///         @a countSelfIntersections) and what was done.
MeshRepair repairMesh(TriangleMesh& mesh, double separation, bool countSelfIntersections = true);

/// A mesh a writer refused (nothing written), with what was found and done: a report can
/// still state the counts.
class MeshRefused : public DefectiveOutput {
 public:
  MeshRefused(const std::string& what, const MeshRepair& repair)
      : DefectiveOutput(what), repair_(repair) {}
  /// The defects before the repair and those left, which refused the mesh.
  const MeshRepair& repair() const { return repair_; }

 private:
  MeshRepair repair_;
};

/// What a writer does with a repaired mesh: nothing when @a repair.after has no defect
/// (self-intersections included where they were counted), else refuse it.
/// \throw MeshRefused (a DefectiveOutput) naming @a path, the defects left and those before
///        the repair, and carrying @a repair.
void requireWritable(const MeshRepair& repair, const std::string& path);

/// The tolerance (mesh units^2) of findDefects' zero-area test for a mesh within @a bounds:
/// a triangle is zero-area when twice its area is not above 1e-12 * (bounds' diagonal)^2.
double zeroAreaTolerance(const Box3& bounds);

/// A vertex of a window onto a mesh that arrives piece by piece (ValidStlStream): its
/// triangles may still grow (open); are all present but it waits for a neighbour (complete);
/// are all present and it is examined and repaired now, once (settling); or it was examined
/// before and some of its triangles were written (settled: never moved again).
enum class VertexState : uint8_t { open, complete, settling, settled };

/// The defects findDefects counts (no self-intersections), over a window's settling vertices
/// and its ready triangles (no open vertex, a settling one): each edge counted at the end
/// that settles first, so the windows of a mesh together count what findDefects counts.
/// @a zeroAreaTol: mesh units^2 (zeroAreaTolerance of the whole mesh's bounds).
MeshDefects findWindowDefects(const TriangleMesh& window, const std::vector<VertexState>& state,
                              double zeroAreaTol);

/// repairMesh's repair on a window: ready zero-area triangles dropped, pinched settling
/// vertices split (copies settling), unused vertices dropped with their states; settled
/// vertices neither move nor merge. Adds what it did to @a repair (not before/after).
/// \pre every triangle of a settling vertex is in @a window.
void repairWindow(TriangleMesh& window, std::vector<VertexState>& state, double separation,
                  double zeroAreaTol, MeshRepair& repair);

/// Drop the vertices of @a window no triangle uses, with their @a state (triangles
/// renumbered, the rest kept in order).
void dropUnusedWindowVertices(TriangleMesh& window, std::vector<VertexState>& state);

/// @a mesh as a binary STL stores and a reader sees it: coordinates times @a scale, rounded
/// to float, vertices with equal rounded coordinates welded.
TriangleMesh roundedAsWritten(const TriangleMesh& mesh, double scale);

}  // namespace nuoffset
