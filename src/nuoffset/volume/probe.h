/// @file probe.h
/// @brief Point queries of a level set: zero crossings along normals, inside tests and
/// differences of two fields (OpenVDB core and the trilinear sampler only).
#pragma once

#include <vector>

#include "nuoffset/geometry.h"
#include "nuoffset/mesh/triangle_mesh.h"
#include "nuoffset/volume/level_set.h"

namespace nuoffset {

/// For each point p_i with unit direction n_i: the signed distance t (world units) along n_i
/// to the zero crossing of @a grid (trilinear) nearest to p_i that goes from inside to
/// outside, searched within |t| <= reach (world units). Positive t: the surface lies beyond
/// p_i along n_i. NaN where no crossing lies within reach. Parallel; deterministic.
std::vector<double> zeroCrossingsAlong(const openvdb::FloatGrid& grid,
                                       const std::vector<Vec3>& points,
                                       const std::vector<Vec3>& directions, double reach);

/// Whether the ray p + t d, 0 < t0 <= t <= t1 (world units), enters the inside of @a grid
/// (phi < 0, by the sign of active and inactive values). Steps by |phi|, at least one voxel.
bool rayEntersInside(const openvdb::FloatGrid& grid, const Vec3& p, const Vec3& d, double t0,
                     double t1);

/// How far a mesh lies from a level set's zero set (world units).
struct MeshDeviation {
  double max = 0;  ///< over every sample point off sharp features
  double rms = 0;
  size_t samples = 0;
  /// Samples in sharp-feature cells (with normals), measured against the cell's Hermite
  /// planes, and in cells next to them: bounded by the sharp-feature placement, not by the
  /// mesh's bound.
  double featureMax = 0;
  size_t featureSamples = 0;
};

/// The distance from @a mesh to the zero set of @a grid (world units), estimated to first
/// order as |phi| / |grad phi| with the trilinear phi and its gradient in the sample's cell
/// (exact for a planar zero set of a linear field), at every vertex and on each triangle in
/// rows parallel to its longest edge, rows and points no more than a voxel apart (the
/// centroid of one whose edges are all within a voxel). Parallel;
/// deterministic. \pre @a grid's values near the zero set vary like a distance (|grad| near 1).
/// With @a normals (Hermite normals of @a grid, as erodeByCureShape gives them), samples in
/// sharp-feature cells (corner normals more than 8 degrees apart) are measured against the
/// cell's Hermite planes instead (exact at the edges and corners of polyhedra), where the
/// trilinear field is bevelled, and counted apart (featureMax, featureSamples), and so are
/// those of cells next to a feature voxel (kernel::cellNearFeature; measured in the
/// trilinear field). @a nearFeatures: kernel::nearFeatureVoxels of @a normals' feature
/// voxels where the caller has them, else they are found here; @a kinks likewise
/// (kernel::kinkedVoxels: only cells with a corner in it can be sharp-feature cells, so only
/// theirs are gathered). With @a perTriangle, also
/// each triangle's largest sample distance off features, its vertices included (world
/// units).
MeshDeviation measureMeshDeviation(const TriangleMesh& mesh, const openvdb::FloatGrid& grid,
                                   const openvdb::Vec3SGrid* normals = nullptr,
                                   std::vector<float>* perTriangle = nullptr,
                                   const openvdb::BoolTree* nearFeatures = nullptr,
                                   const openvdb::BoolTree* kinks = nullptr);

/// A float grid "deviation" with @a a's topology restricted to |phi_a| < band (world units):
/// phi_a - phi_b, i.e. how far b's surface lies beyond a's (world units, positive where b is
/// bigger), exact for parallel planar surfaces and first-order elsewhere.
openvdb::FloatGrid::Ptr fieldDifference(const openvdb::FloatGrid& a, const openvdb::FloatGrid& b,
                                        double band);

}  // namespace nuoffset
