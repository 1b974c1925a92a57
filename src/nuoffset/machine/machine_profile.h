/// @file machine_profile.h
/// @brief Machine profiles: the galvo geometry, bullet, platform and unit of a machine.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "nuoffset/shape/galvo_shape.h"
#include "nuoffset/units.h"

namespace nuoffset {

/// A machine profile. All lengths in @ref unit.
struct MachineProfile {
  std::string name;
  std::string description;
  Unit unit = Unit::Inch;
  double mirrorHeight = 0;     ///< L: mirror height above the curing plane (> 0)
  double beamRadius = 0;       ///< a = b: bullet half-width (> 0)
  double cureDepth = 0;        ///< c: bullet depth along the beam (> 0)
  double layerThickness = 0;   ///< default layer thickness (> 0)
  double refractionIndex = 1;  ///< resin index; 1 = no refraction (default)
  double platformX = 0;        ///< platform extent in x, centred on the origin (> 0)
  double platformY = 0;        ///< platform extent in y, centred on the origin (> 0)
  /// Measured cure shapes (calibration_table.h); empty = the analytic galvo model. A relative
  /// path in a profile file is resolved against the profile's folder.
  std::string calibrationTable;
  /// Measured cure-profile samples (sampled_profiles.h); empty = none. Exclusive with
  /// @ref calibrationTable.
  std::string sampledProfiles;

  BulletParams bullet() const { return {beamRadius, beamRadius, cureDepth}; }
  PlatformSize platformSize() const { return {platformX, platformY, unit}; }
  /// Throws BadInput naming the offending field when a value is out of range.
  void validate() const;
};

/// Overrides from the command line; unset fields keep the profile's value.
struct ProfileOverrides {
  std::optional<double> mirrorHeight, beamRadius, cureDepth, refractionIndex;
  std::optional<std::string> calibrationTable, sampledProfiles;
};

/// Load a profile by built-in name (a file NAME.json in the assets folder) or by file path.
/// Throws BadInput (unknown name, bad JSON, bad values) naming the file and the field.
MachineProfile loadMachineProfile(const std::string& nameOrPath);

/// Parse a profile from JSON text; @a origin names the source in messages.
MachineProfile parseMachineProfile(const std::string& jsonText, const std::string& origin);

/// Apply overrides and validate.
MachineProfile applyOverrides(MachineProfile p, const ProfileOverrides& o);

/// The folder that holds the built-in assets (machines/, demo/).
std::string assetsDirectory();

/// The cure-shape model of a profile: the calibration table or sampled profiles if the profile
/// names one, else the analytic galvo model; with @a uniform, that model's platform-centre
/// shape everywhere (today's practice). Throws BadInput for unreadable or bad model files.
std::unique_ptr<CureShape> makeCureShape(const MachineProfile& p, bool uniform);

}  // namespace nuoffset
