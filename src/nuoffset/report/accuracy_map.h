/// @file accuracy_map.h
/// @brief The picture of an evaluation: each part seen from above, coloured by deviation, for
/// uniform and location-dependent compensation, and a heat map of the largest
/// uniform-compensation error over the whole platform with the parts marked.
#pragma once

#include <string>
#include <vector>

#include "nuoffset/io/image.h"
#include "nuoffset/pipeline/evaluate.h"
#include "nuoffset/shape/cure_shape.h"

namespace nuoffset {

/// One evaluated part for the picture.
struct AccuracyMapPart {
  std::string label;
  const EvaluateResult* result = nullptr;
  Box3 bounds;  ///< placed part, world units (for the platform footprint)
};

/// What the picture states besides the parts. Lengths in world units.
struct AccuracyMapSetting {
  std::string unit = "in";              ///< the unit named on colour bars
  double platformX = 0, platformY = 0;  ///< platform size (centred at the origin)
};

/// Render the picture (about 1060 pixels wide; taller with more parts).
RgbImage renderAccuracyMap(const std::vector<AccuracyMapPart>& parts, const CureShape& trueShape,
                           const CureShape& uniformShape, const AccuracyMapSetting& setting);

}  // namespace nuoffset
