/// @file place_on_platform.h
/// @brief Units and placement of a part on the platform.
#pragma once

#include <optional>
#include <string>

#include "nuoffset/machine/machine_profile.h"
#include "nuoffset/mesh/triangle_mesh.h"

namespace nuoffset {

/// Where a part goes. By default the mesh coordinates are platform coordinates.
struct Placement {
  /// Rotation about the vertical axis through the part's XY bounding-box centre, degrees
  /// counter-clockwise seen from above; applied first.
  double rotateDegrees = 0;
  /// If set: move the XY bounding-box centre here (world units) and the lowest point to z = 0.
  std::optional<std::array<double, 2>> at;
  /// Extra height of the lowest point above the platform when @ref at is set (world units).
  double lift = 0;
};

/// Convert @a mesh from @a meshUnit to the profile's unit and place it.
/// Refuses (BadInput) a part that leaves the platform: its XY bounds must lie within
/// [-platformX/2, platformX/2] x [-platformY/2, platformY/2] and its lowest point at z >= 0.
/// @a origin names the part in messages.
TriangleMesh placeOnPlatform(TriangleMesh mesh, Unit meshUnit, const Placement& placement,
                             const MachineProfile& profile, const std::string& origin);

}  // namespace nuoffset
