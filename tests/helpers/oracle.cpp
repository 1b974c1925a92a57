#include "helpers/oracle.h"

#include <algorithm>
#include <limits>

namespace oracle {

using nuoffset::cross;
using nuoffset::dot;
using nuoffset::length;
using nuoffset::normalize;

std::array<Vec3, 3> axes(const Machine& m, const Vec3& v) {
  // Beam axis toward the mirror, from the curing plane (the point is cured on the surface).
  Vec3 W = m.uniform ? Vec3{0, 0, 1} : normalize(Vec3{0, 0, m.L} - Vec3{v.x, v.y, 0});
  if (!m.uniform && m.refraction != 1.0) {
    const double thetaAir = std::acos(W.z);
    const double thetaResin = std::asin(std::sin(thetaAir) / m.refraction);
    const double h = std::hypot(W.x, W.y);
    if (h > 0)
      W = {W.x / h * std::sin(thetaResin), W.y / h * std::sin(thetaResin), std::cos(thetaResin)};
  }
  return axesOf(m.a, m.b, m.c, W);
}

std::array<Vec3, 3> axesOf(double a, double b, double c, const Vec3& W) {
  const Vec3 V = normalize(cross(W, Vec3{1, 0, 0}));
  const Vec3 U = cross(V, W);
  return {U * a, V * b, W * c};
}

double support(const Machine& m, const Vec3& v, const Vec3& n) {
  return supportOfAxes(axes(m, v), n);
}

double supportOfAxes(const std::array<Vec3, 3>& A, const Vec3& n) {
  const Vec3 mm{dot(A[0], n), dot(A[1], n), dot(A[2], n)};
  const Vec3 k{A[0].z, A[1].z, A[2].z};
  const double mk = dot(mm, k);
  if (mk <= 0) return length(mm);
  return std::sqrt(std::max(0.0, dot(mm, mm) - mk * mk / dot(k, k)));
}

double sliceSupport(const Machine& m, const Vec3& v, const Vec3& n, double h) {
  // Points A q of the ellipsoid with |q| <= 1 and height (A q)_z = kz.q = -h: a disc of
  // centre -h kz / |kz|^2 and radius sqrt(1 - h^2 / |kz|^2) orthogonal to kz in q space.
  const auto A = axes(m, v);
  const Vec3 kz{A[0].z, A[1].z, A[2].z};
  const double kk = dot(kz, kz);
  if (h * h > kk) return -std::numeric_limits<double>::infinity();
  const Vec3 mm{dot(A[0], n), dot(A[1], n), dot(A[2], n)};
  const Vec3 mPerp = mm - kz * (dot(mm, kz) / kk);
  return dot(mm, kz * (-h / kk)) + std::sqrt(1 - h * h / kk) * length(mPerp);
}

std::array<Vec3, 6> Box::normals() const {
  const double t = rotateDegrees * M_PI / 180, c = std::cos(t), s = std::sin(t);
  const Vec3 ex{c, s, 0}, ey{-s, c, 0}, ez{0, 0, 1};
  return {ex, ex * -1.0, ey, ey * -1.0, ez, ez * -1.0};
}

std::array<double, 6> Box::offsets() const {
  const auto n = normals();
  const double h[6] = {size.x / 2, size.x / 2, size.y / 2, size.y / 2, size.z / 2, size.z / 2};
  std::array<double, 6> d{};
  for (int i = 0; i < 6; ++i) d[i] = dot(n[i], centre) + h[i];
  return d;
}

std::array<double, 6> boxToolpathFaces(const Machine& m, const Box& box, const Vec3& v) {
  const auto n = box.normals();
  const auto d = box.offsets();
  std::array<double, 6> out{};
  for (int i = 0; i < 6; ++i) out[i] = dot(n[i], v) - d[i] + support(m, v, n[i]);
  return out;
}

std::array<double, 6> boxDilationFaces(const Machine& m, const Box& box, const Vec3& v) {
  const auto n = box.normals();
  const auto d = box.offsets();
  std::array<double, 6> out{};
  for (int i = 0; i < 6; ++i) out[i] = dot(n[i], v) - d[i] - support(m, v, n[i]);
  return out;
}

double boxToolpath(const Machine& m, const Box& box, const Vec3& v) {
  const auto f = boxToolpathFaces(m, box, v);
  return *std::max_element(f.begin(), f.end());
}

double sphereToolpath(const Machine& m, const Vec3& c, double r, const Vec3& v) {
  return maximizeOverShape(m, v, [&](const Vec3& y) { return length(y - c) - r; });
}

}  // namespace oracle
