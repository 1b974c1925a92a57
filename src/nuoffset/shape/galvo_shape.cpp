#include "nuoffset/shape/galvo_shape.h"

#include <cmath>

#include "nuoffset/errors.h"

namespace nuoffset {

namespace {
void checkBullet(const BulletParams& b) {
  auto ok = [](double x) { return std::isfinite(x) && x > 0; };
  if (!ok(b.beamRadiusU) || !ok(b.beamRadiusV))
    throw BadInput("beam radius must be a positive finite length");
  if (!ok(b.cureDepth)) throw BadInput("cure depth must be a positive finite length");
}
LocalShape makeShape(const BulletParams& b, const Vec3& W) {
  const auto f = beamFrame(W);
  return LocalShape({f[0] * b.beamRadiusU, f[1] * b.beamRadiusV, f[2] * b.cureDepth});
}
}  // namespace

std::array<Vec3, 3> beamFrame(const Vec3& W) {
  const Vec3 V = normalize(cross(W, {1, 0, 0}));
  const Vec3 U = cross(V, W);
  return {U, V, W};
}

GalvoShape::GalvoShape(const BulletParams& bullet, double mirrorHeight, double refractionIndex)
    : bullet_(bullet), mirrorHeight_(mirrorHeight), refractionIndex_(refractionIndex) {
  checkBullet(bullet_);
  if (!std::isfinite(mirrorHeight_) || mirrorHeight_ <= 0)
    throw BadInput("mirror height must be a positive finite length above the platform");
  if (!std::isfinite(refractionIndex_) || refractionIndex_ < 1.0)
    throw BadInput("refraction index must be a finite number >= 1");
}

Vec3 GalvoShape::beamAxis(const Vec3& v) const {
  // The point is cured when it lies on the resin surface, L below the mirror.
  Vec3 W = normalize(Vec3{-v.x, -v.y, mirrorHeight_});
  if (refractionIndex_ != 1.0) {
    const double h = std::hypot(W.x, W.y);  // sin(theta_air)
    if (h > 0) {
      const double hr = h / refractionIndex_;  // sin(theta_resin)
      const double s = hr / h;
      W = {W.x * s, W.y * s, std::sqrt(1.0 - hr * hr)};
    }
  }
  return W;
}

LocalShape GalvoShape::at(const Vec3& v) const {
  return makeShape(bullet_, beamAxis(v));
}

double GalvoShape::beamAngle(const Vec3& v) const {
  const Vec3 W = beamAxis(v);
  return std::atan2(std::hypot(W.x, W.y), W.z);
}

UniformShape::UniformShape(const BulletParams& bullet) {
  checkBullet(bullet);
  shape_ = makeShape(bullet, {0, 0, 1});
}

}  // namespace nuoffset
