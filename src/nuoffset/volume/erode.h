/// @file erode.h
/// @brief Erosion of a part level set by a location-dependent cure shape (DESIGN section 3).
#pragma once

#include <cstddef>

#include "nuoffset/progress.h"
#include "nuoffset/shape/cure_shape.h"
#include "nuoffset/volume/level_set.h"

namespace nuoffset {

/// Options of erodeByCureShape.
struct ErodeOptions {
  /// Half-width of the output band, voxels: phi_H is computed where |phi_H| < halfWidth and
  /// clamped to +-halfWidth (world units: halfWidth * voxel size) elsewhere.
  double halfWidth = 3.0;
  /// Maximum support-point iterations per voxel after seeding.
  int maxIterations = 12;
  /// Largest second difference of phi_F (voxel units) for a leaf to count as free of kinks;
  /// kinked leaves get six more seeds per voxel (see erodeByCureShape).
  float kinkTolerance = 0.004f;
  /// Interior band of @a part in voxels (its inside clamp value is -interiorBand voxels), so
  /// that the clamp is not mistaken for a kink; 0 = unknown.
  double interiorBand = 0;
  ProgressFn progress;  ///< stage "erode"; may cancel
};

/// Counters of the erosion kernel, for reports and benchmarks.
struct ErodeStats {
  size_t voxels = 0;          ///< active voxels visited
  size_t clampedOutside = 0;  ///< settled as phi_H >= halfWidth
  size_t clampedInside = 0;   ///< settled as phi_H <= -halfWidth by the upper bound
  size_t coverSettled = 0;    ///< of those, by the covering balls' bound (kinked leaves)
  size_t exact = 0;           ///< voxels whose phi_H was maximised exactly
  size_t samples = 0;         ///< trilinear evaluations of phi_F
  size_t lineSearches = 0;    ///< voxels that needed the direction search (concave regions)
  size_t leaves = 0;          ///< leaf nodes processed
  size_t smoothLeaves = 0;    ///< of which free of kinks (gradient seed only)
  size_t propagated = 0;      ///< voxels improved by a neighbour's optimum
  /// Add another run's (or thread's) counters.
  void merge(const ErodeStats& other);
};

/// The toolpath level set phi_H(v) = max over y in E_v of phi_F(y) (world units, negative
/// inside), for every active voxel v of @a part, where E_v is @a shape's cure shape at v's
/// platform position (the grid's world space = platform coordinates).
///
/// The maximum is found exactly for planar and smoothly curved phi_F: seeded with the
/// closed-form support point of the gradient at v (plus six fixed directions in leaves where
/// phi_F has kinks, i.e. near edges and corners of F), then refined
/// by the optimality iteration y <- v + u*(grad phi_F(y)); in kinked leaves each voxel then
/// also tries its neighbours' optima (a forward and a backward sweep over the leaf), which
/// finds maxima in basins its own seeds missed. Every evaluated value is a lower
/// bound (y lies in E_v), and phi_F(v) + extent(E_v) is the upper bound that settles deep
/// voxels. The result is *not* a distance field: renormalize before meshing.
///
/// @param part  a level set whose interior band is at least extent(E)/voxel + halfWidth + 1
///              voxels deep and exterior band at least halfWidth voxels; uniform voxels.
/// @return      a grid with the part's topology; voxels outside the output band are inactive
///              and hold +-halfWidth * voxelSize.
openvdb::FloatGrid::Ptr erodeByCureShape(const openvdb::FloatGrid& part, const CureShape& shape,
                                         const ErodeOptions& options = {},
                                         ErodeStats* stats = nullptr);

/// The local offset sigma_v(n) (world units, >= 0: how far the surface moves inward), with n
/// the part's outward normal (normalized gradient of @a part), on the part's voxels within
/// @a bandVoxels of its surface. For colouring in Houdini or Blender.
openvdb::FloatGrid::Ptr compensationField(const openvdb::FloatGrid& part, const CureShape& shape,
                                          double bandVoxels);

}  // namespace nuoffset
