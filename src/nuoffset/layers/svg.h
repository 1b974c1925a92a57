/// @file svg.h
/// @brief SVG previews of laser layers: contours coloured outer / hole, a scale bar, and
/// optionally the target part's slice underneath.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "nuoffset/layers/contour.h"

namespace nuoffset {

/// What every layer picture shares: the drawn region and the unit named on the scale bar.
struct SvgFrame {
  std::array<double, 4> bounds{};  ///< xmin, ymin, xmax, ymax (world units)
  std::string unit = "in";
};

/// Write one layer as SVG to @a path (atomically). @a target, if given, is the part's own
/// slice at the same height, drawn in grey underneath. Throws IoError.
void writeLayerSvg(const std::string& path, const Layer& layer, const Layer* target,
                   const SvgFrame& frame);

/// Write one SVG per layer into folder @a dir as layer_00001.svg, ... (with @a targets, if
/// not empty, matched by index). Returns the number of files written.
size_t writeLayerSvgs(const std::string& dir, const std::vector<Layer>& layers,
                      const std::vector<Layer>& targets, const std::string& unit);

}  // namespace nuoffset
