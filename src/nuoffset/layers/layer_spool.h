/// @file layer_spool.h
/// @brief Layers parked on disk: each part of a job slices into its own spool as soon as its
/// toolpath is ready, and the platform's layer file is written at the end by merging the
/// spools by height, one layer of each at a time. Memory does not grow with the layer count.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "nuoffset/layers/layer_sink.h"

namespace nuoffset {

/// A temporary file of layers (exact doubles), removed when the spool dies.
class LayerSpool final : public LayerSink {
 public:
  /// A spool beside @a nearPath (same folder, hidden temporary name). \throw IoError
  explicit LayerSpool(const std::string& nearPath);
  ~LayerSpool() override;
  void add(const Layer& layer) override;
  /// Append @a layers layers spooled elsewhere: @a bytes, another spool's file (an MPI
  /// rank's). \throw IoError
  void addSpooled(const std::string& bytes, size_t layers);
  /// Close the file for reading. \throw IoError
  void finish() override;
  size_t layerCount() const { return count_; }
  const std::string& path() const;

 private:
  struct File;
  std::unique_ptr<File> file_;
  size_t count_ = 0;
};

/// Pass the layers of @a spools (each finished, ascending z) to @a sink in ascending z; layers
/// of equal z are one layer, their contours, borders, hatches and references in spool order.
/// Holds one layer per spool at a time. Returns the number of layers passed on.
/// \throw IoError when a spool cannot be read back.
size_t mergeLayerSpools(const std::vector<const LayerSpool*>& spools, LayerSink& sink);

}  // namespace nuoffset
