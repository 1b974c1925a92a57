// The cure-shape models against the independent formulas of tests/helpers/oracle.
#include <gtest/gtest.h>

#include <random>

#include "helpers/oracle.h"
#include "nuoffset/errors.h"
#include "nuoffset/machine/machine_profile.h"
#include "nuoffset/shape/galvo_shape.h"

using namespace nuoffset;

namespace {

Vec3 randomUnit(std::mt19937& rng) {
  std::normal_distribution<double> n;
  return normalize(Vec3{n(rng), n(rng), n(rng)});
}

TEST(GalvoShape, SupportMatchesClosedFormOracle) {
  const GalvoShape galvo({0.005, 0.005, 0.015}, 30.53);
  const oracle::Machine m = oracle::viperPro();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> x(-15, 15), y(-12.5, 12.5);
  for (int i = 0; i < 2000; ++i) {
    const Vec3 v{x(rng), y(rng), 0.3};
    const Vec3 n = randomUnit(rng);
    EXPECT_NEAR(galvo.support(v, n), oracle::support(m, v, n), 1e-12);
  }
}

TEST(GalvoShape, SupportEqualsDenseMaximumOverShape) {
  // The closed form must equal max n.u over the clipped ellipsoid found numerically.
  const GalvoShape galvo({0.005, 0.005, 0.015}, 30.53);
  const oracle::Machine m = oracle::viperPro();
  std::mt19937 rng(3);
  for (int i = 0; i < 200; ++i) {
    const Vec3 v{15 * (i % 3 - 1.0), 12.5 * ((i / 3) % 3 - 1.0), 0};
    const Vec3 n = randomUnit(rng);
    const double numeric =
        oracle::maximizeOverShape(m, v, [&](const Vec3& yy) { return dot(n, yy - v); });
    EXPECT_NEAR(galvo.support(v, n), numeric, 1e-9) << "i=" << i;
  }
}

TEST(GalvoShape, SupportPointIsInShapeAndAttainsSupport) {
  const GalvoShape galvo({0.005, 0.005, 0.015}, 13.7);
  std::mt19937 rng(11);
  for (int i = 0; i < 2000; ++i) {
    const Vec3 v{(i % 21) - 10.0, (i % 17) - 8.0, 0};
    const Vec3 n = randomUnit(rng);
    const LocalShape E = galvo.at(v);
    const Vec3 u = E.supportPoint(n);
    EXPECT_LE(u.z, 1e-12);  // below the cut plane: the clip is a cut, not a projection
    const auto A = *E.semiAxes();
    double p2 = 0;
    for (int k = 0; k < 3; ++k) p2 += std::pow(dot(A[k], u) / dot(A[k], A[k]), 2);
    EXPECT_LE(p2, 1 + 1e-9);
    EXPECT_NEAR(dot(n, u), E.support(n), 1e-12);
  }
  // Straight up: the top disc is optimal, support 0.
  EXPECT_NEAR(galvo.support({10, 8, 0}, {0, 0, 1}), 0.0, 1e-15);
}

TEST(GalvoShape, BoundarySamplesLieOnLowerSurfaceAndRim) {
  const GalvoShape galvo({0.005, 0.005, 0.015}, 30.53);
  const Vec3 v{14, -11, 0};
  const auto samples = galvo.boundarySamples(v, 16, 64);
  const LocalShape E = galvo.at(v);
  const auto A = *E.semiAxes();
  size_t rim = 0;
  for (const Vec3& u : samples) {
    EXPECT_LE(u.z, 1e-12);
    double p2 = 0;
    for (int k = 0; k < 3; ++k) p2 += std::pow(dot(A[k], u) / dot(A[k], A[k]), 2);
    EXPECT_NEAR(p2, 1.0, 1e-9);  // on the ellipsoid surface (lower part or rim)
    rim += std::fabs(u.z) < 1e-12;
  }
  EXPECT_EQ(rim, 64u);
  // The largest n.u over the samples approaches the support from below.
  const Vec3 n = normalize(Vec3{1, 0.3, -0.4});
  double best = -1;
  for (const Vec3& u : samples) best = std::max(best, dot(n, u));
  EXPECT_LE(best, E.support(n) + 1e-15);
  EXPECT_GT(best, E.support(n) * 0.99);
}

TEST(GalvoShape, CentreIsTheUniformBullet) {
  const BulletParams b{0.005, 0.005, 0.015};
  const GalvoShape galvo(b, 30.53);
  const UniformShape uniform(b);
  for (const Vec3& n : {Vec3{1, 0, 0}, Vec3{0, -1, 0}, Vec3{0, 0, -1}, Vec3{0, 0, 1}}) {
    EXPECT_NEAR(galvo.support({0, 0, 0}, n), uniform.support({7, -3, 0}, n), 1e-15);
  }
  EXPECT_NEAR(uniform.support({7, -3, 0}, {1, 0, 0}), 0.005, 1e-15);
  EXPECT_NEAR(uniform.support({7, -3, 0}, {0, 0, -1}), 0.015, 1e-15);
  EXPECT_NEAR(uniform.support({7, -3, 0}, {0, 0, 1}), 0.0, 1e-15);
}

TEST(GalvoShape, BeamAngleAtViperProCornerIsTheSeeds) {
  const MachineProfile p = loadMachineProfile("viper-pro-like");
  const auto shape = makeCureShape(p, false);
  EXPECT_NEAR(shape->beamAngle({15, 12.5, 0}) * 180 / M_PI, 32.6, 0.05);
  const MachineProfile hr = loadMachineProfile("viper-hr-like");
  EXPECT_NEAR(makeCureShape(hr, false)->beamAngle({5, 5, 0}) * 180 / M_PI, 11.3, 0.05);
}

TEST(GalvoShape, RefractionFollowsSnell) {
  const BulletParams b{0.005, 0.005, 0.015};
  const GalvoShape plain(b, 30.53), one(b, 30.53, 1.0), resin(b, 30.53, 1.5);
  const Vec3 corner{15, 12.5, 0};
  for (const Vec3& n : {Vec3{1, 0, 0}, Vec3{0, 0, -1}, normalize(Vec3{1, 1, -1})})
    EXPECT_EQ(plain.support(corner, n), one.support(corner, n));
  const double air = plain.beamAngle(corner), inResin = resin.beamAngle(corner);
  EXPECT_NEAR(std::sin(inResin), std::sin(air) / 1.5, 1e-12);
  oracle::Machine m = oracle::viperPro();
  m.refraction = 1.5;
  EXPECT_NEAR(resin.support(corner, {0, 0, -1}), oracle::support(m, corner, {0, 0, -1}), 1e-12);
  EXPECT_NEAR(resin.support(corner, {1, 0, 0}), oracle::support(m, corner, {1, 0, 0}), 1e-12);
}

TEST(GalvoShape, BadParametersAreRefused) {
  EXPECT_THROW(GalvoShape({0, 0.005, 0.015}, 30), BadInput);
  EXPECT_THROW(GalvoShape({0.005, 0.005, -1}, 30), BadInput);
  EXPECT_THROW(GalvoShape({NAN, 0.005, 0.015}, 30), BadInput);
  EXPECT_THROW(GalvoShape({0.005, 0.005, 0.015}, -2), BadInput);
  EXPECT_THROW(GalvoShape({0.005, 0.005, 0.015}, 30, 0.5), BadInput);
}

}  // namespace
