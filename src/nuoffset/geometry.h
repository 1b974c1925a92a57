/// @file geometry.h
/// @brief Small, dependency-free vector types used by the public API.
#pragma once

#include <array>
#include <cmath>
#include <vector>

namespace nuoffset {

/// A 3-vector of doubles (a point or a direction; units as documented by the user of it).
struct Vec3 {
  double x = 0, y = 0, z = 0;

  constexpr Vec3() = default;
  constexpr Vec3(double x_, double y_, double z_) : x(x_), y(y_), z(z_) {}

  constexpr double operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
  double& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
  constexpr Vec3 operator+(const Vec3& o) const { return {x + o.x, y + o.y, z + o.z}; }
  constexpr Vec3 operator-(const Vec3& o) const { return {x - o.x, y - o.y, z - o.z}; }
  constexpr Vec3 operator-() const { return {-x, -y, -z}; }
  constexpr Vec3 operator*(double s) const { return {x * s, y * s, z * s}; }
  constexpr Vec3 operator/(double s) const { return {x / s, y / s, z / s}; }
  Vec3& operator+=(const Vec3& o) {
    x += o.x;
    y += o.y;
    z += o.z;
    return *this;
  }
  Vec3& operator-=(const Vec3& o) {
    x -= o.x;
    y -= o.y;
    z -= o.z;
    return *this;
  }
  Vec3& operator*=(double s) {
    x *= s;
    y *= s;
    z *= s;
    return *this;
  }
};

inline constexpr Vec3 operator*(double s, const Vec3& v) {
  return v * s;
}
inline constexpr double dot(const Vec3& a, const Vec3& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
inline constexpr Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double length(const Vec3& a) {
  return std::sqrt(dot(a, a));
}
inline Vec3 normalize(const Vec3& a) {
  const double l = length(a);
  return l > 0 ? a / l : Vec3{};
}
inline bool isFinite(const Vec3& a) {
  return std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z);
}

/// @a p with each coordinate rounded to the nearest float: what a float file (STL, 3MF)
/// stores. Write it this way only: GCC 12.2's SLP vectorizer folds the round trip
/// double(float(d)) of two neighbouring coordinates away at -O2 and -O3 (x and y came back
/// unrounded, z rounded); the empty asm makes the floats exist, so nothing folds.
inline Vec3 roundedToFloat(const Vec3& p) {
  float f[3] = {float(p.x), float(p.y), float(p.z)};
#if defined(__GNUC__)
  asm("" : "+m"(f));
#endif
  return {double(f[0]), double(f[1]), double(f[2])};
}

/// An axis-aligned box; empty when min > max.
struct Box3 {
  Vec3 min{HUGE_VAL, HUGE_VAL, HUGE_VAL};
  Vec3 max{-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};

  void expand(const Vec3& p) {
    for (int i = 0; i < 3; ++i) {
      min[i] = std::fmin(min[i], p[i]);
      max[i] = std::fmax(max[i], p[i]);
    }
  }
  bool empty() const { return min.x > max.x || min.y > max.y || min.z > max.z; }
  /// Whether @a p lies in the box, faces included.
  bool contains(const Vec3& p) const {
    return p.x >= min.x && p.x <= max.x && p.y >= min.y && p.y <= max.y && p.z >= min.z &&
           p.z <= max.z;
  }
  /// Whether @a p lies in the box, its lower faces included and its upper ones not: boxes
  /// that share faces then hold each point once.
  bool containsHalfOpen(const Vec3& p) const {
    return p.x >= min.x && p.x < max.x && p.y >= min.y && p.y < max.y && p.z >= min.z &&
           p.z < max.z;
  }
  Vec3 size() const { return max - min; }
  Vec3 center() const { return (min + max) * 0.5; }
};

/// Whether @a p lies in one of @a boxes (closed boxes, Box3::contains).
inline bool insideAny(const Vec3& p, const std::vector<Box3>& boxes) {
  for (const Box3& b : boxes)
    if (b.contains(p)) return true;
  return false;
}

}  // namespace nuoffset
