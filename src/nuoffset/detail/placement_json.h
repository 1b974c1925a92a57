/// @file placement_json.h
/// @brief The part-placement fields both JSON reports share (internal; needs nlohmann-json).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "nuoffset/geometry.h"

namespace nuoffset::detail {

/// mesh_unit, rotate_degrees, placed_at ([x, y] or null) and bounds {min, max}.
inline nlohmann::json placementJson(const std::string& meshUnit, double rotateDegrees, bool placed,
                                    double atX, double atY, const Box3& b) {
  using nlohmann::json;
  return {{"mesh_unit", meshUnit},
          {"rotate_degrees", rotateDegrees},
          {"placed_at", placed ? json::array({atX, atY}) : json(nullptr)},
          {"bounds", {{"min", {b.min.x, b.min.y, b.min.z}}, {"max", {b.max.x, b.max.y, b.max.z}}}}};
}

}  // namespace nuoffset::detail
