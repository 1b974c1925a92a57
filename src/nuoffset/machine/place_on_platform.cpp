#include "nuoffset/machine/place_on_platform.h"

#include <cmath>
#include <sstream>

#include "nuoffset/errors.h"

namespace nuoffset {

TriangleMesh placeOnPlatform(TriangleMesh mesh, Unit meshUnit, const Placement& placement,
                             const MachineProfile& profile, const std::string& origin) {
  mesh.scale(unitScale(meshUnit, profile.unit));
  if (placement.rotateDegrees != 0) {
    if (!std::isfinite(placement.rotateDegrees)) throw BadInput("--rotate must be finite");
    const Vec3 c = mesh.bounds().center();
    const double t = placement.rotateDegrees * M_PI / 180.0, ct = std::cos(t), st = std::sin(t);
    for (auto& v : mesh.vertices) {
      const double x = v.x - c.x, y = v.y - c.y;
      v.x = c.x + ct * x - st * y;
      v.y = c.y + st * x + ct * y;
    }
  }
  if (placement.at) {
    const auto& at = *placement.at;
    if (!std::isfinite(at[0]) || !std::isfinite(at[1]) || !std::isfinite(placement.lift))
      throw BadInput("--at must be two finite numbers X,Y");
    const Box3 b = mesh.bounds();
    const Vec3 shift{at[0] - b.center().x, at[1] - b.center().y, placement.lift - b.min.z};
    for (auto& v : mesh.vertices) v += shift;
  }
  const Box3 b = mesh.bounds();
  const double hx = 0.5 * profile.platformX, hy = 0.5 * profile.platformY;
  const double eps = 1e-9 * std::max(profile.platformX, profile.platformY);
  std::ostringstream os;
  const std::string u = " " + unitName(profile.unit);
  if (b.min.x < -hx - eps || b.max.x > hx + eps || b.min.y < -hy - eps || b.max.y > hy + eps) {
    os << origin << ": the part leaves the platform of '" << profile.name << "' ("
       << profile.platformX << " x " << profile.platformY << u
       << ", centred on the origin): its XY bounds are x " << b.min.x << ".." << b.max.x << ", y "
       << b.min.y << ".." << b.max.y << u << ". Place it with --at X,Y, or check --units.";
    throw BadInput(os.str());
  }
  if (b.min.z < -eps) {
    os << origin << ": the part reaches below the platform (lowest z = " << b.min.z << u
       << "); use --at X,Y to set it on the platform";
    throw BadInput(os.str());
  }
  return mesh;
}

}  // namespace nuoffset
