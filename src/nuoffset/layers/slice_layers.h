/// @file slice_layers.h
/// @brief A toolpath level set cut into laser layers: the contours the beam draws and, when
/// asked, their fill, streamed to a LayerSink in ascending z.
#pragma once

#include <memory>
#include <optional>
#include <vector>

#include "nuoffset/layers/contour.h"
#include "nuoffset/layers/hatch.h"
#include "nuoffset/layers/layer_sink.h"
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
  int part = 1;  ///< label id stored in every contour and hatch
  /// Fill each layer (fillLayer with its plane index k); none = contours only.
  std::optional<HatchOptions> hatch;
  /// If set, each layer's `reference` gets this level set's section at the same z (the
  /// target part under the toolpath in previews).
  const openvdb::FloatGrid* reference = nullptr;
  ProgressFn progress;  ///< stage "slice"; may cancel
};

/// What a slicing run made.
struct SliceStats {
  size_t layers = 0;    ///< layers with material (the ones passed on)
  size_t contours = 0;  ///< contours over all layers
  size_t hatches = 0;   ///< hatch vectors over all layers
  PathLengths lengths;  ///< marked and jump lengths over all layers (world units)
  /// The most layers held in memory at once: a constant (the batch), whatever the height.
  size_t maxLayersHeld = 0;
};

/// Slice @a toolpath (a level set, negative inside; its zero set is the toolpath, it need
/// not be a distance field) at every layer plane within its extent and pass the layers with
/// material to @a sink in ascending z, a batch at a time: memory does not grow with the layer
/// count. Parallel within a batch; deterministic. Does not call sink.finish().
/// \throw BadInput (bad thickness or hatch options), Cancelled, and what the sink throws.
SliceStats sliceLayers(const openvdb::FloatGrid& toolpath, const SliceOptions& options,
                       LayerSink& sink);

/// The same, collected in memory (small outputs, tests).
std::vector<Layer> sliceLayers(const openvdb::FloatGrid& toolpath, const SliceOptions& options);

/// sliceLayers for a level set that exists only a tile at a time (a tiled compensate()):
/// each tile's section pieces are cut from its own cells as it comes, held (32 bytes per
/// cell a contour crosses, over all layers), and linked across the seams at the end. The
/// layers are those sliceLayers makes from the assembled grid, byte for byte.
class TiledSlicer {
 public:
  /// SliceOptions::reference is not read: each tile's reference comes with addTile.
  /// \throw BadInput as sliceLayers (bad thickness or hatch options).
  explicit TiledSlicer(const SliceOptions& options);
  ~TiledSlicer();
  TiledSlicer(const TiledSlicer&) = delete;
  TiledSlicer& operator=(const TiledSlicer&) = delete;

  /// Take the tile of @a toolpath whose leaves have their origin in @a cells (index space,
  /// x and y; z unbounded), and the same tile of the reference level set (@a reference;
  /// given with every tile or none: each layer's `reference` is then its section).
  /// \pre the tiles are leaf-aligned, disjoint and given in order of increasing y, then x
  /// (any order of whole rows works too: only the pieces' set matters); @a toolpath holds
  /// the assembled grid's values, bit for bit, in @a cells and one voxel beyond in +x and +y.
  void addTile(const openvdb::FloatGrid& toolpath, const openvdb::CoordBBox& cells,
               const openvdb::FloatGrid* reference = nullptr);

  /// Link, simplify, fill and pass the layers to @a sink in ascending z, as sliceLayers.
  /// Does not call sink.finish(). \throw Cancelled, and what the sink throws.
  SliceStats finish(LayerSink& sink);

  size_t heldBytes() const;  ///< the pieces held now

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace nuoffset
