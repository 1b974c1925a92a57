/// @file samples_off_zero.h
/// @brief Keep a mesher's samples off the zero: a sample nearer the zero set than a floor is
/// pushed out to it, and put back afterwards.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "nuoffset/volume/level_set.h"

namespace nuoffset {

/// The floor (voxels) of SamplesOffZero for the predicted part's mesh: as far as the STL
/// writers part touching sheets (kSheetSeparationVoxels), far below its accuracy.
constexpr double kSampleFloorVoxels = 0.01;

/// While it lives, every active voxel v of a level set's leaves (its band: the mesher's
/// samples) with |v| < floor (world units) is replaced by +floor or -floor by its sign (0
/// counts as outside, as the mesher counts it); the destructor puts the old values back, bit
/// for bit.
///
/// Why: a feature thinner than the voxels (a wall or slit the samples straddle) leaves
/// samples within rounding of zero between samples of the other sign. The mesher then makes
/// two sheets around each such sample, a float ulp or less apart: as written they touch,
/// cross within the file's tolerance and leave zero-area needles no repair can remove. With
/// the floor, each sheet lies at least about floor / (1 + floor) voxels from the sample,
/// so the sheets of such a feature are about 2 floor voxels apart. Elsewhere a surface
/// moves by at most about floor voxels.
/// \pre @a grid is not read or written by anyone else while it lives; its topology stays.
class SamplesOffZero {
 public:
  /// @a floorWorld: world units, >= 0 (0: nothing changes).
  SamplesOffZero(openvdb::FloatGrid& grid, double floorWorld);
  ~SamplesOffZero();
  SamplesOffZero(const SamplesOffZero&) = delete;
  SamplesOffZero& operator=(const SamplesOffZero&) = delete;

  /// The samples pushed out.
  size_t count() const { return count_; }

 private:
  struct Moved {
    uint32_t offset;  ///< the sample's offset in its leaf
    float value;      ///< its value before
  };
  std::vector<openvdb::FloatTree::LeafNodeType*> leaves_;
  std::vector<std::vector<Moved>> moved_;  ///< per leaf of leaves_
  size_t count_ = 0;
};

}  // namespace nuoffset
