/// @file sampled_profiles.h
/// @brief Measured cure-profile boundaries as point samples on a grid over the platform.
///
/// File format (CSV, one header line, `#` comments, blank lines ignored):
/// @code
///   # unit: in                      (optional; default: the machine profile's unit)
///   x,y,px,py,pz
///   -15,-12.5,0.0012,-0.0049,-0.0003
/// @endcode
/// Each row is one point (px, py, pz) on the boundary of the cured region of a path point at
/// grid node (x, y), relative to that path point (lengths; pz <= 0: the resin cures below
/// the drawn surface). Rows of one node need not be adjacent or ordered. The nodes must form
/// a full rectangular grid; each holds 4 to 10000 samples.
///
/// The shape at a node is the convex hull of its samples; its support function is
/// sigma(n) = max over the samples of n.p, exact, with no hull built. Between nodes the
/// shapes are combined in the Minkowski sense with the bilinear weights w_k:
/// sigma_v(n) = sum_k w_k sigma_k(n), which interpolates the supports (and thus the offsets)
/// bilinearly. The erosion and the continuous simulation use the same kernel as for the
/// analytic model; the layered simulation needs an ellipsoid model.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "nuoffset/shape/cure_shape.h"
#include "nuoffset/units.h"

namespace nuoffset {

/// Sample sets on a rectangular grid (world units).
struct SampledProfiles {
  std::string origin;
  std::vector<double> xs, ys;              ///< increasing node coordinates
  std::shared_ptr<const SampleSets> sets;  ///< (*sets)[j * xs.size() + i] at (xs[i], ys[j])
};

/// Parse profiles; lengths are converted from the file's unit (default @a unit) to @a unit.
/// Throws BadInput naming @a origin, the line and the problem.
SampledProfiles parseSampledProfiles(const std::string& text, const std::string& origin, Unit unit);
/// Read and parse a profile file.
SampledProfiles readSampledProfiles(const std::string& path, Unit unit);

/// Sample the boundary of @a model's shapes (ellipsoid or sampled) at nodes every @a spacing
/// over @a platform: @a rings latitude rings of @a perRing points on the lower
/// surface plus the rim, per node (see LocalShape::boundarySamples).
std::string formatSampledProfiles(const CureShape& model, const PlatformSize& platform,
                                  double spacing, int rings, int perRing);

/// The cure-shape model of sampled profiles (see the file comment). Parts outside the grid
/// are refused by checkCovers(); at() clamps to the grid's edge.
class SampledShape final : public CureShape {
 public:
  explicit SampledShape(SampledProfiles profiles);

  std::string name() const override { return "sampled"; }
  std::string source() const override { return "sampled profiles '" + p_.origin + "'"; }
  LocalShape at(const Vec3& v) const override;
  /// The tilt from vertical of the bullet's long axis: the direction to each node's farthest
  /// sample, bilinearly weighted (the beam axis when c is the longest semi-axis).
  double beamAngle(const Vec3& v) const override;
  std::optional<PlatformRegion> domain() const override;

 private:
  SampledProfiles p_;
};

}  // namespace nuoffset
