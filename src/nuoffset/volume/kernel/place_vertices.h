/// @file place_vertices.h
/// @brief (internal, volume/) The mesher's vertices placed and untangled: where each of
/// volumeToMesh's points goes (its cell's quadratic-error point at sharp features, else onto
/// the trilinear zero crossing), how folds step back, and the triangles in STL's winding.
/// Used by volume/extract (which runs volumeToMesh). OpenVDB core only.
#pragma once

#include <openvdb/openvdb.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "nuoffset/geometry.h"
#include "nuoffset/mesh/triangle_mesh.h"
#include "nuoffset/volume/kernel/trilinear_field.h"

namespace nuoffset::kernel {

/// volumeToMesh's output: world-space points, triangles and quads (OpenVDB's winding).
struct RawMesh {
  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> tris;
  std::vector<openvdb::Vec4I> quads;
};

/// The cell of a mesher point (world space).
inline openvdb::Coord cellOf(const openvdb::Vec3s& world, const openvdb::math::Transform& xform) {
  return kernel::cellOf(xform.worldToIndex(openvdb::Vec3d(world)));
}

/// Placement::sharp: at the quadratic-error point, or moved halfway back to the projection.
constexpr uint8_t kAtSharpPoint = 1, kHalfwayBack = 2;

/// Where each vertex went: out[i] (world units); for vertices at or near a quadratic-error
/// point (sharp[i]), smooth[i] is where the projection would have put it.
struct Placement {
  std::vector<Vec3> smooth;
  std::vector<uint8_t> sharp;
  /// Whether each vertex is counted (ExtractOptions::countedIn); empty: all are.
  std::vector<uint8_t> counted;
  bool isCounted(size_t v) const { return counted.empty() || counted[v]; }
  size_t sharpCount() const {
    size_t n = 0;
    for (size_t v = 0; v < sharp.size(); ++v) n += sharp[v] && isCounted(v);
    return n;
  }
};

/// Place every vertex (world units): at its cell's quadratic-error point in sharp-feature
/// cells (with @a normalGrid: Hermite normals; vertices whose mesher point lies in @a pinned,
/// world boxes, get none), else the mesher's point moved onto the trilinear zero crossing
/// (@a projectionSteps Newton steps).
void placeVertices(const openvdb::FloatGrid& grid, const RawMesh& raw,
                   const openvdb::Vec3SGrid* normalGrid, const std::vector<Box3>& pinned,
                   int projectionSteps, std::vector<Vec3>& out, Placement& placed);

/// What untangleVertices did.
struct Untangled {
  size_t undone = 0;       ///< moved back from a sharp position
  size_t unprojected = 0;  ///< moved back to the mesher's point
  size_t checked = 0;      ///< triangles checked first (near large moves)
  size_t found = 0;        ///< crossing pairs among them
  size_t left = 0;         ///< crossing pairs left among those rechecked
};

/// Untangle folds: the vertices of triangles that cross another step back, a sharp vertex
/// halfway to its projected position and then to it (the halfway point may already undo the
/// fold, and it stays nearer the edge), a projected one to the mesher's own point
/// (volumeToMesh's polygons around its own points do not cross within a cell), and the
/// triangles around the moved vertices are checked again, up to kUntanglePasses times. The
/// first check covers the triangles near a vertex placed far from the mesher's point (a fold
/// needs one); later ones every triangle whose box meets a moved triangle's, and the pairs no
/// vertex of which could move (at the mesher's point already, or in @a pinned: world boxes).
/// The crossing test reads the points as a writer stores them: scaled by @a writtenScale
/// (world to file unit) and rounded to float. Rounding moves a point by up to half an ulp and
/// tilts a small triangle's plane, so a pair that only touches in double can cross in the file
/// (the Menger sponge at 0.006 in with sharp features: 0 pairs in double, 2 in the file).
/// @a firstCheck, when given, replaces the first check's triangles (crossings found
/// elsewhere, among single cells, where no move was large).
constexpr int kUntanglePasses = 8;
constexpr double kFoldMoveVoxels = 0.1;
constexpr int kFoldRings = 2;
Untangled untangleVertices(TriangleMesh& mesh, Placement& placed, const RawMesh& raw,
                           double voxelSize, const std::vector<Box3>& pinned, double writtenScale,
                           const std::vector<uint32_t>* firstCheck = nullptr);

/// The triangles of @a raw, outward (STL's winding), quads split along the shorter diagonal.
std::vector<std::array<uint32_t, 3>> triangulate(const RawMesh& raw,
                                                 const std::vector<Vec3>& vertices);

}  // namespace nuoffset::kernel
