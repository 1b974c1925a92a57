// --layers / --layer-thickness / --layer-format / --cli-format / --svg / --hatch-*: shared by
// compensate, slice and job. Layers stream from the slicer into the files as they are cut.
#pragma once

#include <CLI/CLI.hpp>
#include <array>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "nuoffset/geometry.h"
#include "nuoffset/layers/hatch.h"
#include "nuoffset/layers/layer_sink.h"
#include "nuoffset/layers/slice_layers.h"
#include "nuoffset/machine/machine_profile.h"
#include "nuoffset/progress.h"
#include "nuoffset/report/report.h"
#include "nuoffset/volume/level_set.h"

namespace cli {

struct LayerFlags {
  std::string output;  // .cli or .slc path; empty = no layers
  double thickness = 0, firstLayer = 0, simplify = 0;
  std::string format = "ascii";  // CLI encoding (--cli-format)
  std::string layerFormat;       // --layer-format: cli, cli-binary, slc; "" = by extension
  std::string svgDir;
  /// Hatching (profile unit, degrees) as the flags give it; spacing 0 = contours only.
  nuoffset::HatchOptions fill;
  /// Add the flags; @a outputName is "--layers" (compensate, job) or "-o,--output" (slice).
  void add(CLI::App& app, const std::string& outputName, bool outputRequired = false);
  bool wanted() const { return !output.empty(); }
  /// "cli", "cli-binary" or "slc": --layer-format, else the extension (.slc), else --cli-format.
  std::string resolvedFormat() const;
  bool slc() const { return resolvedFormat() == "slc"; }
  std::optional<nuoffset::HatchOptions> hatch() const;
  /// Refuse bad combinations before any work (BadInput naming the flag): missing thickness,
  /// missing SVG folder, output folders that do not exist, bad hatch values, and borders that
  /// would consume every section of a part within @a partBounds (profile units; each section
  /// lies inside them, so an inset of half their smaller width leaves nothing).
  void check(const std::vector<std::string>& inputs,
             const std::vector<nuoffset::Box3>& partBounds = {}) const;
};

/// The layer files of one output, in the output unit: the CLI or SLC file (when @a layerFile)
/// and the SVGs (when the flags ask and @a svg). Layers added in profile units are scaled by
/// @a scale (profile unit to output unit) on the way. Nothing is in place until finish().
class LayerOutputs {
 public:
  /// @a svgBounds: the region every SVG shows (xmin, ymin, xmax, ymax; profile units).
  LayerOutputs(const LayerFlags& flags, const std::string& layerPath, bool layerFile, bool svg,
               const std::vector<std::pair<int, std::string>>& labels, nuoffset::Unit outUnit,
               double scale, const std::array<double, 4>& svgBounds);
  ~LayerOutputs();
  nuoffset::LayerSink& sink();
  void finish();

 private:
  std::unique_ptr<nuoffset::LayerSink> file_;
  std::unique_ptr<nuoffset::LayerSink> svg_;
  nuoffset::LayerFanOut fan_;
  std::unique_ptr<nuoffset::ScaledLayerSink> scaled_;
};

/// The slicer's options for @a flags, label id @a part; @a reference as SliceOptions'.
nuoffset::SliceOptions sliceOptions(const LayerFlags& flags, int part,
                                    const openvdb::FloatGrid* reference,
                                    const nuoffset::ProgressFn& progress);

/// Slice @a toolpath (profile units) with @a flags into @a sink, label id @a part; with
/// @a reference, each layer carries that level set's section too (previews).
nuoffset::SliceStats sliceToolpath(const openvdb::FloatGrid& toolpath, const LayerFlags& flags,
                                   int part, const openvdb::FloatGrid* reference,
                                   const nuoffset::ProgressFn& progress, nuoffset::LayerSink& sink);

/// The report's layers block for a layer file @a file written with @a flags.
nuoffset::LayerReport layerReport(const LayerFlags& flags, const std::string& file,
                                  const nuoffset::SliceStats& stats);

/// The xy box of @a boxes, for SVG frames.
std::array<double, 4> planBounds(const std::vector<nuoffset::Box3>& boxes);

}  // namespace cli
