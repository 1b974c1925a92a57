// --layers / --layer-thickness / --cli-format / --svg: shared by compensate, slice and job.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <utility>
#include <vector>

#include "nuoffset/layers/contour.h"
#include "nuoffset/machine/machine_profile.h"
#include "nuoffset/progress.h"
#include "nuoffset/volume/level_set.h"

namespace cli {

struct LayerFlags {
  std::string output;  // .cli path; empty = no layers
  double thickness = 0, firstLayer = 0, simplify = 0;
  std::string format = "ascii";
  std::string svgDir;
  /// Add the flags; @a outputName is "--layers" (compensate, job) or "-o,--output" (slice).
  void add(CLI::App& app, const std::string& outputName, bool outputRequired = false);
  bool wanted() const { return !output.empty(); }
  /// Refuse bad combinations before any work (BadInput): missing thickness, missing SVG
  /// folder, output folders that do not exist.
  void check(const std::vector<std::string>& inputs) const;
};

/// Slice @a toolpath (world units) with @a flags, label id @a part.
std::vector<nuoffset::Layer> sliceToolpath(const openvdb::FloatGrid& toolpath,
                                           const LayerFlags& flags, int part,
                                           const nuoffset::ProgressFn& progress);

/// Merge the layers of several parts by height (same planes), contours in part order.
std::vector<nuoffset::Layer> mergeLayers(const std::vector<std::vector<nuoffset::Layer>>& parts);

/// Write the CLI file (coordinates in @a meshUnit) and, if asked, the SVGs (with @a targets
/// underneath when not empty). Labels are (id, text) pairs.
void writeLayerOutputs(const LayerFlags& flags, std::vector<nuoffset::Layer> layers,
                       std::vector<nuoffset::Layer> targets,
                       const std::vector<std::pair<int, std::string>>& labels,
                       const nuoffset::MachineProfile& machine, nuoffset::Unit meshUnit);

}  // namespace cli
