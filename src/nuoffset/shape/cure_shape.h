/// @file cure_shape.h
/// @brief The cure-shape interface: what the laser cures around a path point.
///
/// All lengths here are in world units (the machine profile's unit, e.g. inches).
/// A cure shape E_v is given relative to its path point v: the set E_v - v.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "nuoffset/geometry.h"
#include "nuoffset/units.h"

namespace nuoffset {

/// Boundary samples of measured cure shapes, one point set per calibration node (world units,
/// relative to the path point, z <= 0). Shared, immutable, by every LocalShape built on them.
using SampleSets = std::vector<std::vector<Vec3>>;

/// The cure shape E_v - v at one path point, in one of two forms:
/// - **ellipsoid** (the analytic models and calibration tables): a solid ellipsoid with
///   orthogonal semi-axes, cut by the horizontal plane through its centre; only the part
///   below the plane (z <= 0, relative to the path point) remains. This is the "bullet" a
///   laser cures below the resin surface (DESIGN section 2). The columns of A are the scaled
///   semi-axes (a U, b V, c W) in world units; support() is the closed form.
/// - **sampled** (measured profiles): the Minkowski combination sum_k w_k conv(S_k) of the
///   convex hulls of up to four sample sets with weights w_k >= 0 summing to 1 (the bilinear
///   interpolation of four calibration nodes). Its support is exact from the samples:
///   sigma(n) = sum_k w_k max over p in S_k of n.p.
/// The point reflection -E (the part above the plane, z >= 0) is the same type with
/// keepsAbove() set; the forward simulation (dilation) works with it.
class LocalShape {
 public:
  LocalShape() = default;
  /// @param axes  the three semi-axis vectors (world units); need not be unit but must be
  ///              mutually orthogonal.
  /// @param keepAbove  keep the half z >= 0 instead of z <= 0.
  explicit LocalShape(const std::array<Vec3, 3>& axes, bool keepAbove = false);

  /// The sampled form: sum over k < @a count of weights[k] * conv(sets[nodes[k]]).
  static LocalShape sampled(std::shared_ptr<const SampleSets> sets,
                            const std::array<uint32_t, 4>& nodes,
                            const std::array<double, 4>& weights, int count);

  /// The three semi-axis vectors a U, b V, c W (in this shape's units; the third is along
  /// the beam, pointing up toward the mirror): the ellipsoid form's. None for the sampled
  /// form, which has no axes (and no slices: sliceAt() needs the axes).
  std::optional<std::array<Vec3, 3>> semiAxes() const {
    if (sets_) return std::nullopt;
    return axes_;
  }
  /// True for the upper half (z >= 0), i.e. the reflection of a cure shape.
  bool keepsAbove() const { return keepAbove_; }
  /// The point reflection -E = { -u : u in E } (the ellipsoid is symmetric, so only the kept
  /// half changes).
  LocalShape reflected() const {
    LocalShape r = *this;
    r.keepAbove_ = !keepAbove_;
    r.k_ = -k_;
    return r;
  }
  /// E scaled by @a s > 0 about the path point (e.g. 1 / voxel size for voxel units).
  LocalShape scaled(double s) const {
    LocalShape r = *this;
    for (auto& a : r.axes_) a = a * s;
    r.k_ = r.k_ * s;
    r.kk_ *= s * s;
    r.scale_ *= s;
    return r;
  }

  /// Support function sigma(n) = max over u in E of n.u (world units; n need not be unit,
  /// the result scales with |n|). Exact closed form, DESIGN section 3; for the sampled form
  /// the weighted sum of the sample sets' maxima.
  double support(const Vec3& n) const {
    if (sets_) return sampledSupport(n);
    const Vec3 m{dot(axes_[0], n), dot(axes_[1], n), dot(axes_[2], n)};
    const double mm = dot(m, m), mk = dot(m, k_);
    if (mk <= 0.0 || kk_ == 0.0) return std::sqrt(mm);
    const double r = mm - mk * mk / kk_;
    return r > 0.0 ? std::sqrt(r) : 0.0;
  }

  /// A point u* of E where n.u is maximal (world units, relative to the path point).
  Vec3 supportPoint(const Vec3& n) const {
    if (sets_) return sampledSupportPoint(n);
    Vec3 m{dot(axes_[0], n), dot(axes_[1], n), dot(axes_[2], n)};
    const double mk = dot(m, k_);
    Vec3 p;
    if (mk > 0.0 && kk_ > 0.0) {  // the maximiser sits on the rim
      const double m0 = length(m);
      m -= k_ * (mk / kk_);
      const double len = length(m);
      // n is (nearly) +z: every rim point is optimal to rounding, and the direction of the
      // residue is noise that may leave the plane; take v itself (n.u = 0 there too).
      if (!(len > 1e-9 * m0)) return {};
      p = m / len;
      p -= k_ * (dot(p, k_) / kk_);  // back onto the plane k.p = 0 exactly (to rounding)
    } else {
      const double len = length(m);
      if (!(len > 0.0)) return {};
      p = m / len;
    }
    return axes_[0] * p.x + axes_[1] * p.y + axes_[2] * p.z;
  }

  /// Samples of the boundary of E: @a rings latitude rings on the lower surface and the rim
  /// ellipse, @a perRing points each. World units, relative to the path point.
  std::vector<Vec3> boundarySamples(int rings, int perRing) const;

  /// Largest distance of any point of E from the path point (world units).
  double extent() const;

  /// Reach below the path point: max over E of -u_z (world units, >= 0).
  double depth() const { return support({0, 0, -1}); }

  /// The smallest half-size of the shape (world units, > 0 for a proper shape): the shortest
  /// semi-axis of the ellipsoid form; for the sampled form the smallest reach along +-x, +-y
  /// and down. What a voxel must resolve (voxelSizeForTolerance).
  double smallestReach() const;

  /// Reach above the path point: max over E of u_z (world units, >= 0; 0 unless reflected).
  double height() const { return support({0, 0, 1}); }

  /// The horizontal cross-section { u in the full ellipsoid : u_z = h } (world units): an
  /// ellipse, or empty when |h| exceeds the ellipsoid's vertical reach. Used by the layered
  /// simulation, where a layer's cure at depth h below the drawn plane is this slice.
  struct Slice {
    bool empty = true;
    Vec3 centre{};               ///< world units, relative to the path point; centre.z == h
    std::array<Vec3, 2> axes{};  ///< semi-axis vectors in the plane (z components 0)
    /// Point of the slice maximising n.u for a horizontal direction n (n_z ignored).
    Vec3 supportPoint(const Vec3& n) const;
  };
  /// \pre the ellipsoid form (semiAxes() is set).
  Slice sliceAt(double h) const;

  /// The rim of E: its boundary on the cut plane z = 0, computed once for several queries.
  class Rim {
   public:
    /// The rim point maximising n.u for a horizontal direction @a n (n_z ignored for the
    /// ellipsoid form; relative to the path point, in the shape's units). For the sampled
    /// form, whose widest points along horizontal directions lie on the rim, the support
    /// point of @a n.
    Vec3 supportPoint(const Vec3& n) const {
      return sampled_ ? sampled_->supportPoint(n) : slice_.supportPoint(n);
    }

   private:
    friend class LocalShape;
    const LocalShape* sampled_ = nullptr;  ///< the sampled form (it must outlive the rim)
    Slice slice_;                          ///< the ellipsoid form's slice at height 0
  };
  Rim rim() const;

 private:
  double sampledSupport(const Vec3& n) const;
  Vec3 sampledSupportPoint(const Vec3& n) const;

  // Sampled form: u = sign * scale * sum_k w_k p_k with p_k in sets_[nodes_[k]].
  std::shared_ptr<const SampleSets> sets_;
  std::array<uint32_t, 4> nodes_{};
  std::array<double, 4> weights_{};
  int count_ = 0;
  double scale_ = 1;
  // Ellipsoid form.
  std::array<Vec3, 3> axes_{};
  Vec3 k_{};       // c^T A with c the clip normal (+z, or -z when keepAbove_): kept k.p <= 0
  double kk_ = 0;  // |k|^2
  bool keepAbove_ = false;
};

/// A rectangle of the platform (world units, platform coordinates).
struct PlatformRegion {
  double xMin = 0, xMax = 0, yMin = 0, yMax = 0;
};

/// A platform centred on the origin: [-x/2, x/2] x [-y/2, y/2], lengths in @ref unit.
struct PlatformSize {
  double x = 0, y = 0;
  Unit unit = Unit::Inch;
};

/// A location-dependent cure-shape model: for every platform point v, the shape E_v.
///
/// Platform frame: origin at the platform centre on the resin surface, z up (world units).
/// Implementations must be thread-safe for concurrent calls to const methods.
class CureShape {
 public:
  virtual ~CureShape() = default;

  /// Short model name, for reports and metadata ("galvo", "uniform", ...).
  virtual std::string name() const = 0;

  /// Where the model comes from, for messages ("the galvo model", "calibration table 'x'").
  virtual std::string source() const { return "the " + name() + " model"; }

  /// The platform rectangle where the model is defined (world units); none = everywhere.
  virtual std::optional<PlatformRegion> domain() const { return std::nullopt; }

  /// Throw BadInput, naming @a what and source(), when the XY extent of @a bounds (world
  /// units) leaves domain(). Call it before computing with a part.
  void checkCovers(const Box3& bounds, const std::string& what) const;

  /// The local shape E_v - v at platform point @a v (world units).
  virtual LocalShape at(const Vec3& v) const = 0;

  /// Whether E_v depends on v's height (z). The built-in models draw every layer on the
  /// resin surface, so they depend on (x, y) only, which lets the erosion share one shape per
  /// voxel column.
  virtual bool dependsOnHeight() const { return false; }

  /// Angle between the beam axis and the vertical at @a v, in radians.
  virtual double beamAngle(const Vec3& v) const = 0;

  /// Support sigma_v(n) (world units): how far E_v reaches along direction n from v.
  double support(const Vec3& v, const Vec3& n) const { return at(v).support(n); }

  /// Boundary samples of E_v: lower surface and rim (world units, relative to v).
  std::vector<Vec3> boundarySamples(const Vec3& v, int rings, int perRing) const {
    return at(v).boundarySamples(rings, perRing);
  }
};

/// The largest error today's practice makes at platform point (x, y): max over directions n
/// (16 horizontal, 8 inclined 45 degrees down, straight down) of |sigma_true(n) -
/// sigma_uniform(n)| (world units). Up-facing directions have zero support in both models.
double largestUniformError(const CureShape& trueShape, const CureShape& uniformShape, double x,
                           double y);

}  // namespace nuoffset
