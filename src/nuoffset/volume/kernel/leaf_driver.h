/// @file leaf_driver.h
/// @brief (internal, volume/) The one driver of every per-leaf kernel of the erosion and the
/// dilation: parallel over the leaves of a copy of the input, with progress, cancellation and
/// the output band's clamps. OpenVDB core only.
#pragma once

#include <cmath>
#include <functional>

#include "nuoffset/progress.h"
#include "nuoffset/volume/kernel/leaf_block.h"
#include "nuoffset/volume/level_set.h"
#include "nuoffset/volume/morphology.h"

namespace nuoffset::kernel {

/// What a kernel does to one leaf of the output (a copy of the input's leaf): read the input
/// through @a input, work in @a block (one per thread, reused), count in @a stats (one per
/// thread). It may set any voxel of @a leaf; inactive voxels are reset to +-background by
/// their sign afterwards.
using LeafKernelFn = std::function<void(LeafT& leaf, const InputAccessor& input, LeafBlock& block,
                                        MorphologyStats& stats)>;

/// Names and clamp of one run.
struct LeafRun {
  const char* stage;          ///< progress stage, e.g. "erode"
  const char* gridName;       ///< name of the output grid
  const char* cancelMessage;  ///< message of the Cancelled thrown when progress cancels
  float background;           ///< world units, > 0: the output band's clamp value
  const openvdb::CoordBBox* region = nullptr;  ///< only the leaves in it (MorphologyOptions)
};

/// Run @a kernel over every leaf of a copy of @a input in parallel (no shared writes), then
/// make every inactive value +-run.background by its sign: a level set with the output band.
/// \return the output grid (a level set named run.gridName); @a stats, if given, the counters
/// of all threads with `leaves` set.
/// \throw Cancelled when @a progress cancels.
openvdb::FloatGrid::Ptr cookLeaves(const openvdb::FloatGrid& input, const LeafKernelFn& kernel,
                                   const ProgressFn& progress, const LeafRun& run,
                                   MorphologyStats* stats);

/// \throw BadInput naming @a what unless @a grid has uniform voxels and a linear transform.
void checkUniform(const openvdb::FloatGrid& grid, const char* what);

/// The input band's clamp values in block units (voxels), with a margin of a quarter voxel:
/// @a reach on the side the shape reaches into (options.interiorBand deep; -max float when
/// unknown) and @a far, the grid's background.
void inputClamps(const openvdb::FloatGrid& input, const MorphologyOptions& options, float& reach,
                 float& far);

/// A value within rounding of zero (voxel units) as exactly zero, so that a surface lying on
/// a voxel row (a face at a multiple of the voxel size) has one sign there (zero counts as
/// outside for the mesher) instead of rounding noise, which makes ambiguous cells and pinched,
/// non-manifold vertices.
inline float snapToZero(double v) {
  return std::fabs(v) < 1e-6 ? 0.0f : float(v);
}

}  // namespace nuoffset::kernel
