#include "nuoffset/shape/cure_shape.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "nuoffset/errors.h"

namespace nuoffset {

LocalShape::LocalShape(const std::array<Vec3, 3>& axes, bool keepAbove)
    : axes_(axes), keepAbove_(keepAbove) {
  k_ = {axes_[0].z, axes_[1].z, axes_[2].z};
  if (keepAbove_) k_ = -k_;
  kk_ = dot(k_, k_);
}

LocalShape LocalShape::sampled(std::shared_ptr<const SampleSets> sets,
                               const std::array<uint32_t, 4>& nodes,
                               const std::array<double, 4>& weights, int count) {
  if (!sets || count < 1 || count > 4) throw BadInput("sampled cure shape: no sample sets");
  LocalShape e;
  e.sets_ = std::move(sets);
  e.nodes_ = nodes;
  e.weights_ = weights;
  e.count_ = count;
  for (int k = 0; k < count; ++k)
    if (nodes[k] >= e.sets_->size() || (*e.sets_)[nodes[k]].empty())
      throw BadInput("sampled cure shape: node index out of range");
  return e;
}

double LocalShape::sampledSupport(const Vec3& n) const {
  const Vec3 m = keepAbove_ ? -n : n;
  double s = 0;
  for (int k = 0; k < count_; ++k) {
    double best = -HUGE_VAL;
    for (const Vec3& p : (*sets_)[nodes_[k]]) best = std::max(best, dot(m, p));
    s += weights_[k] * best;
  }
  return scale_ * s;
}

Vec3 LocalShape::sampledSupportPoint(const Vec3& n) const {
  const Vec3 m = keepAbove_ ? -n : n;
  Vec3 u{};
  for (int k = 0; k < count_; ++k) {
    const std::vector<Vec3>& set = (*sets_)[nodes_[k]];
    const Vec3* best = &set.front();
    double bestValue = dot(m, *best);
    for (const Vec3& p : set) {
      const double v = dot(m, p);
      if (v > bestValue) bestValue = v, best = &p;
    }
    u += *best * weights_[k];
  }
  return u * (keepAbove_ ? -scale_ : scale_);
}

LocalShape::Slice LocalShape::sliceAt(double h) const {
  if (sets_)
    throw BadInput(
        "horizontal slices of sampled cure shapes are not available: the layered simulation "
        "needs an ellipsoid model (analytic galvo or a calibration table)");
  // Parameter space: the unit ball |p| <= 1 mapped by u = A p; u_z = z.p with z = A^T e_z.
  // The plane z.p = h cuts the ball in a disc of centre z h / |z|^2 and radius
  // sqrt(1 - h^2 / |z|^2), spanned by two unit vectors orthogonal to z.
  Slice s;
  const Vec3 z{axes_[0].z, axes_[1].z, axes_[2].z};
  const double zz = dot(z, z);
  if (!(zz > 0) || h * h > zz) return s;
  const double rho = std::sqrt(std::max(0.0, 1 - h * h / zz));
  const Vec3 zh = z / std::sqrt(zz);
  const Vec3 e1 = normalize(std::fabs(zh.x) < 0.9 ? cross(zh, {1, 0, 0}) : cross(zh, {0, 1, 0}));
  const Vec3 e2 = cross(zh, e1);
  auto map = [&](const Vec3& p) { return axes_[0] * p.x + axes_[1] * p.y + axes_[2] * p.z; };
  s.empty = false;
  s.centre = map(z * (h / zz));
  s.centre.z = h;
  s.axes = {map(e1 * rho), map(e2 * rho)};
  s.axes[0].z = s.axes[1].z = 0;  // zero to rounding: e1, e2 are orthogonal to z
  return s;
}

Vec3 LocalShape::Slice::supportPoint(const Vec3& n) const {
  // The slice is centre + axes[0] cos t + axes[1] sin t (t over the disc): maximise n.u.
  const double m0 = axes[0].x * n.x + axes[0].y * n.y, m1 = axes[1].x * n.x + axes[1].y * n.y;
  const double len = std::sqrt(m0 * m0 + m1 * m1);
  if (!(len > 0)) return centre;
  return centre + axes[0] * (m0 / len) + axes[1] * (m1 / len);
}

std::vector<Vec3> LocalShape::boundarySamples(int rings, int perRing) const {
  if (sets_) {  // support points of directions spread over the sphere: boundary points
    std::vector<Vec3> out;
    for (int r = 0; r <= 2 * rings; ++r) {
      const double polar = M_PI * r / (2 * rings);
      for (int i = 0; i < (r == 0 || r == 2 * rings ? 1 : perRing); ++i) {
        const double t = 2 * M_PI * i / perRing;
        out.push_back(supportPoint(
            {std::sin(polar) * std::cos(t), std::sin(polar) * std::sin(t), std::cos(polar)}));
      }
    }
    return out;
  }
  // Parameter space: the unit ball cut by k.p <= 0. Its boundary is the half sphere
  // { |p| = 1, k.p <= 0 } (the lower surface) whose edge, k.p = 0, maps to the rim ellipse.
  // Cutting is not projecting: points are generated on the cut surface, never moved onto it.
  const double klen = std::sqrt(kk_);
  const Vec3 kh = klen > 0 ? k_ / klen : Vec3{0, 0, 1};
  const Vec3 e1 = normalize(std::fabs(kh.x) < 0.9 ? cross(kh, {1, 0, 0}) : cross(kh, {0, 1, 0}));
  const Vec3 e2 = cross(kh, e1);
  std::vector<Vec3> out;
  out.reserve(static_cast<size_t>(rings + 1) * perRing + 1);
  auto map = [&](const Vec3& p) { return axes_[0] * p.x + axes_[1] * p.y + axes_[2] * p.z; };
  out.push_back(map(-kh));  // lowest point of the parameter half sphere
  for (int r = 1; r <= rings; ++r) {
    const double alpha = 0.5 * M_PI * r / rings;  // r == rings is the rim
    for (int i = 0; i < perRing; ++i) {
      const double t = 2 * M_PI * i / perRing;
      const Vec3 p = (e1 * std::cos(t) + e2 * std::sin(t)) * std::sin(alpha) - kh * std::cos(alpha);
      out.push_back(map(p));
    }
  }
  return out;
}

double LocalShape::extent() const {
  if (sets_) {  // an upper bound: the weighted sum of each set's farthest sample
    double e = 0;
    for (int k = 0; k < count_; ++k) {
      double far = 0;
      for (const Vec3& p : (*sets_)[nodes_[k]]) far = std::max(far, length(p));
      e += weights_[k] * far;
    }
    return scale_ * e;
  }
  // Orthogonal semi-axes: the farthest point of the full ellipsoid is the longest semi-axis.
  return std::max({length(axes_[0]), length(axes_[1]), length(axes_[2])});
}

double LocalShape::smallestReach() const {
  if (!sets_) return std::min({length(axes_[0]), length(axes_[1]), length(axes_[2])});
  double smallest = depth();
  for (const Vec3& n : {Vec3{1, 0, 0}, Vec3{-1, 0, 0}, Vec3{0, 1, 0}, Vec3{0, -1, 0}})
    smallest = std::min(smallest, support(n));
  return smallest;
}

LocalShape::Rim LocalShape::rim() const {
  Rim r;
  if (sets_)
    r.sampled_ = this;
  else
    r.slice_ = sliceAt(0);
  return r;
}

void CureShape::checkCovers(const Box3& b, const std::string& what) const {
  const auto d = domain();
  if (!d || b.empty()) return;
  if (b.min.x >= d->xMin && b.max.x <= d->xMax && b.min.y >= d->yMin && b.max.y <= d->yMax) return;
  std::ostringstream os;
  os << what << ": the part spans x " << b.min.x << " to " << b.max.x << ", y " << b.min.y << " to "
     << b.max.y << ", outside " << source() << ", which covers x " << d->xMin << " to " << d->xMax
     << ", y " << d->yMin << " to " << d->yMax << " only (the model is not extrapolated)";
  throw BadInput(os.str());
}

double largestUniformError(const CureShape& t, const CureShape& u, double x, double y) {
  const Vec3 v{x, y, 0};
  const LocalShape et = t.at(v), eu = u.at(v);
  double worst = std::fabs(et.support({0, 0, -1}) - eu.support({0, 0, -1}));
  for (int i = 0; i < 16; ++i) {
    const double a = 2 * M_PI * i / 16;
    const Vec3 h{std::cos(a), std::sin(a), 0};
    worst = std::max(worst, std::fabs(et.support(h) - eu.support(h)));
    if (i % 2 == 0) {
      const Vec3 d = normalize(h + Vec3{0, 0, -1});
      worst = std::max(worst, std::fabs(et.support(d) - eu.support(d)));
    }
  }
  return worst;
}

}  // namespace nuoffset
