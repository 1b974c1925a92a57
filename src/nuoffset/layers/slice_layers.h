/// @file slice_layers.h
/// @brief A toolpath level set cut into laser layers: the contours the beam draws.
#pragma once

#include <vector>

#include "nuoffset/layers/contour.h"
#include "nuoffset/progress.h"
#include "nuoffset/volume/level_set.h"

namespace nuoffset {

/// Options of sliceLayers. Lengths in world units.
struct SliceOptions {
  double layerThickness = 0;  ///< T > 0
  /// Height of the plane k = 0; layers are drawn at z_k = firstLayer + k T for k >= 1, at
  /// the top of each layer, wherever the toolpath has material.
  double firstLayer = 0;
  /// Douglas-Peucker tolerance; 0 = a twentieth of a voxel. Every dropped point lies within
  /// it of the kept polyline.
  double simplifyTolerance = 0;
  int part = 1;         ///< label id stored in every contour
  ProgressFn progress;  ///< stage "slice"; may cancel
};

/// Slice @a toolpath (a level set, negative inside; its zero set is the toolpath, it need
/// not be a distance field) at every layer plane within its extent. Layers with no material
/// are omitted. Parallel over layers; deterministic. Throws BadInput, Cancelled.
std::vector<Layer> sliceLayers(const openvdb::FloatGrid& toolpath, const SliceOptions& options);

}  // namespace nuoffset
