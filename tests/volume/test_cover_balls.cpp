// The erosion's covering balls (volume/kernel/cover_balls.h): every point of the cure shape must
// lie in a kept ball, or the upper bound they give would settle voxels wrongly.
#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "nuoffset/machine/machine_profile.h"
#include "nuoffset/volume/kernel/cover_balls.h"

using namespace nuoffset;

namespace {

bool covered(const kernel::CoverBalls& b, const Vec3& u) {
  for (int k = 0; k < b.count; ++k)
    if (length(u - b.centre[size_t(k)]) <= b.radius[size_t(k)] + 1e-9) return true;
  return false;
}

}  // namespace

TEST(CoverBalls, CoverTheCureShapeEverywhereOnThePlatform) {
  const MachineProfile p = loadMachineProfile("viper-pro-like");
  auto shape = makeCureShape(p, false);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(-1, 1), frac(0, 1);
  size_t points = 0;
  for (const Vec3& at : {Vec3{0, 0, 0}, Vec3{14.9, 12.4, 0}, Vec3{-14.9, 3, 0}, Vec3{7, -12, 0}})
    for (bool reflect : {false, true}) {
      // Voxel units at 0.002 in, as the erosion (reflected: the dilation) uses it.
      LocalShape E = shape->at(at).scaled(1 / 0.002);
      if (reflect) E = E.reflected();
      const kernel::CoverBalls balls(E);
      ASSERT_GT(balls.count, 0);
      double widest = 0;
      for (int k = 0; k < balls.count; ++k) widest = std::max(widest, balls.radius[size_t(k)]);
      // Tighter than the one ball around the path point the Lipschitz bound uses.
      EXPECT_LT(widest, 0.5 * E.extent());
      std::vector<Vec3> samples = E.boundarySamples(24, 48);
      for (int i = 0; i < 4000; ++i) {  // support points (what the maximiser samples)
        const Vec3 d{unit(rng), unit(rng), unit(rng)};
        if (dot(d, d) > 0) samples.push_back(E.supportPoint(d));
      }
      const size_t boundary = samples.size();
      for (size_t i = 0; i < boundary; ++i) samples.push_back(samples[i] * frac(rng));  // inside
      for (const Vec3& u : samples) {
        ASSERT_TRUE(covered(balls, u))
            << "point " << u.x << " " << u.y << " " << u.z << " at (" << at.x << ", " << at.y << ")"
            << (reflect ? " reflected" : "");
        ++points;
      }
    }
  std::printf("%zu points of 8 shapes, all inside their covering balls\n", points);
}

TEST(CoverBalls, LeaveOutOnlyBallsOutsideTheKeptHalf) {
  // A bullet: semi-axes 1.75, 1.75, 7.5 voxels, vertical. Of its 8 slabs along the long axis
  // the 4 above the path plane hold no point of E, the other 4 are kept.
  const LocalShape E({Vec3{1.75, 0, 0}, Vec3{0, 1.75, 0}, Vec3{0, 0, 7.5}});
  const kernel::CoverBalls b(E);
  EXPECT_EQ(b.count, 4);
  for (int k = 0; k < b.count; ++k) EXPECT_LT(b.centre[size_t(k)].z, 0);
  EXPECT_EQ(kernel::CoverBalls(E.reflected()).count, 4);
}
