/// @file galvo_shape.h
/// @brief The analytic galvanometer-mirror model (DESIGN section 2) and today's uniform model.
#pragma once

#include "nuoffset/shape/cure_shape.h"

namespace nuoffset {

/// Parameters of a clipped-ellipsoid bullet, world units.
struct BulletParams {
  double beamRadiusU = 0.005;  ///< semi-axis a along U (world units, > 0)
  double beamRadiusV = 0.005;  ///< semi-axis b along V (world units, > 0)
  double cureDepth = 0.015;    ///< semi-axis c along the beam axis W (world units, > 0)
};

/// Galvo SLA: a mirror at height L above the platform centre on the curing plane.
///
/// Every layer is drawn on the resin surface, so the beam that cures a point at
/// (x, y, z) comes from the mirror at distance L above the curing plane: the beam axis is
///     W = normalize(-x, -y, L)      (pointing up toward the mirror)
///     V = normalize(W x (1,0,0)),   U = V x W
/// and E_v = { aU p0 + bV p1 + cW p2 : |p| <= 1, z <= 0 } (relative to v).
/// With refraction index n != 1 the in-resin axis is bent by Snell's law
/// (sin(theta_resin) = sin(theta_air) / n), keeping its azimuth.
class GalvoShape final : public CureShape {
 public:
  /// @param mirrorHeight  L, world units, > 0
  /// @param refractionIndex  resin index; 1 means no refraction (the paper's model)
  GalvoShape(const BulletParams& bullet, double mirrorHeight, double refractionIndex = 1.0);

  std::string name() const override { return "galvo"; }
  LocalShape at(const Vec3& v) const override;
  double beamAngle(const Vec3& v) const override;

  /// The unit beam axis W at platform point v (after refraction).
  Vec3 beamAxis(const Vec3& v) const;

  const BulletParams& bullet() const { return bullet_; }
  double mirrorHeight() const { return mirrorHeight_; }
  double refractionIndex() const { return refractionIndex_; }

 private:
  BulletParams bullet_;
  double mirrorHeight_;
  double refractionIndex_;
};

/// Today's practice: the platform-centre bullet everywhere (vertical beam axis):
/// XY offset by the beam radius and Z offset by the cure depth.
class UniformShape final : public CureShape {
 public:
  explicit UniformShape(const BulletParams& bullet);
  /// One given shape everywhere (e.g. a calibration table's platform-centre shape).
  explicit UniformShape(const LocalShape& shape) : shape_(shape) {}

  std::string name() const override { return "uniform"; }
  LocalShape at(const Vec3&) const override { return shape_; }
  double beamAngle(const Vec3&) const override { return 0.0; }

 private:
  LocalShape shape_;
};

/// The local frame (U, V, W) of DESIGN section 2 for a unit beam axis W (pointing up).
std::array<Vec3, 3> beamFrame(const Vec3& W);

}  // namespace nuoffset
