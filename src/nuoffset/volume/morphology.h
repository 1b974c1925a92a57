/// @file morphology.h
/// @brief Options and counters shared by the erosion and the dilation by a location-dependent
/// cure shape (erode.h, dilate.h).
#pragma once

#include <cstddef>
#include <optional>

#include "nuoffset/progress.h"
#include "nuoffset/volume/level_set.h"

namespace nuoffset {

/// Options of erodeByCureShape, dilateByCureShape and dilateLayered.
struct MorphologyOptions {
  /// Half-width of the output band, voxels: the result is computed where its magnitude is
  /// below halfWidth and clamped to +-halfWidth (world units: halfWidth * voxel size)
  /// elsewhere.
  double halfWidth = 3.0;
  /// Maximum support-point iterations per voxel after seeding.
  int maxIterations = 12;
  /// Largest second difference of the input (voxel units) for a leaf to count as free of
  /// kinks; kinked leaves get more seeds per voxel (see erodeByCureShape).
  float kinkTolerance = 0.004f;
  /// Depth in voxels of the input's band on the side the shape reaches into (the part's
  /// interior for the erosion, the toolpath's exterior for the dilation), so that its clamp
  /// value is not mistaken for a kink; 0 = unknown.
  double interiorBand = 0;
  /// Compute only the leaves in this box of voxels (inclusive, leaf-aligned: a tile and
  /// the ring the mesher reads); the result holds nothing else. Each leaf's values are those
  /// of the run over the whole input, given the input's values within the shape's reach of it.
  /// Unset: every leaf of the input.
  std::optional<openvdb::CoordBBox> region;
  ProgressFn progress;  ///< stage "erode" or "dilate"; may cancel
};

/// Counters of the erosion and dilation kernels, for reports and benchmarks.
struct MorphologyStats {
  size_t voxels = 0;          ///< active voxels visited
  size_t clampedOutside = 0;  ///< settled at +halfWidth (outside the result)
  size_t clampedInside = 0;   ///< settled at -halfWidth by an upper bound
  size_t coverSettled = 0;    ///< of those, by the covering balls' bound (kinked leaves)
  size_t exact = 0;           ///< voxels whose value was maximised exactly
  size_t samples = 0;         ///< trilinear evaluations of the input
  size_t lineSearches = 0;    ///< voxels that needed the direction search (concave regions)
  size_t leaves = 0;          ///< leaf nodes processed
  size_t smoothLeaves = 0;    ///< of which free of kinks (gradient seed only)
  size_t propagated = 0;      ///< voxels improved by a neighbour's optimum (erosion only)
  /// Add another run's (or thread's) counters.
  void merge(const MorphologyStats& other);
};

}  // namespace nuoffset
