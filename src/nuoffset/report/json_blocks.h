/// @file json_blocks.h
/// @brief The placement and machine fields both JSON reports share (internal; needs
/// nlohmann-json).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "nuoffset/geometry.h"
#include "nuoffset/machine/machine_profile.h"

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

/// The machine block: name, cure model, mirror height, beam radius, cure depth, refraction
/// index, platform size (profile units) and the measured-shape file, if any.
inline nlohmann::json machineJson(const MachineProfile& m, const std::string& model) {
  auto fileOrNull = [](const std::string& f) {
    return f.empty() ? nlohmann::json() : nlohmann::json(f);
  };
  return {{"name", m.name},
          {"calibration_table", fileOrNull(m.calibrationTable)},
          {"sampled_profiles", fileOrNull(m.sampledProfiles)},
          {"model", model},
          {"mirror_height", m.mirrorHeight},
          {"beam_radius", m.beamRadius},
          {"cure_depth", m.cureDepth},
          {"refraction_index", m.refractionIndex},
          {"platform", {m.platformX, m.platformY}}};
}

}  // namespace nuoffset::detail
