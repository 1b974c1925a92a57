// Box and sphere oracles for the whole compensate pipeline (DESIGN section 3).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "helpers/mesh_checks.h"
#include "helpers/oracle.h"
#include "helpers/toolpath_stats.h"
#include "nuoffset/machine/machine_profile.h"
#include "nuoffset/mesh/primitives.h"
#include "nuoffset/pipeline/compensate.h"

using namespace nuoffset;

namespace {

constexpr double kVoxel = 0.002;  // inches

struct BoxCase {
  const char* name;
  oracle::Box box;
};

CompensateResult runBox(const oracle::Box& b, bool uniform = false) {
  const MachineProfile p = loadMachineProfile("viper-pro-like");
  auto shape = makeCureShape(p, uniform);
  CompensateOptions o;
  o.voxelSize = kVoxel;
  o.keepGrids = false;
  return compensate(makeBox(b.centre, b.size, b.rotateDegrees), *shape, o);
}

checks::ErrorStats boxErrors(const CompensateResult& r, const oracle::Box& b,
                             const oracle::Machine& m) {
  return checks::toolpathErrors(
      r.toolpath, kVoxel, [&](const Vec3& v) { return oracle::boxToolpath(m, b, v); },
      [&](const Vec3& v) {
        auto f = oracle::boxToolpathFaces(m, b, v);
        std::sort(f.begin(), f.end());
        return f[4] < -3 * kVoxel;  // farther than 3 voxels from every other face plane
      });
}

class BoxOracle : public ::testing::TestWithParam<BoxCase> {};

TEST_P(BoxOracle, FacesMatchExactErosion) {
  const BoxCase& c = GetParam();
  const CompensateResult r = runBox(c.box);
  const auto s = boxErrors(r, c.box, oracle::viperPro());
  std::printf(
      "[box %s] active %zu, faces: %zu vertices, RMS %.4f, max %.4f voxel; all %zu, max %.3f "
      "voxel\n",
      c.name, r.partActiveVoxels, s.faceVertices, s.faceRms, s.faceMax, s.allVertices, s.allMax);
  for (const auto& t : r.timings) std::printf("  %s %.2f s\n", t.stage.c_str(), t.seconds);
  EXPECT_GT(s.faceVertices, 1000u);
  EXPECT_LE(s.faceRms, 0.02);
  EXPECT_LE(s.faceMax, 0.1);
  EXPECT_LE(s.allMax, 1.0);
  EXPECT_EQ(checks::watertightOutward(r.toolpath), "");
}

INSTANTIATE_TEST_SUITE_P(ViperPro, BoxOracle,
                         ::testing::Values(BoxCase{"centre", {{0, 0, 0.5}, {1, 1, 1}, 0}},
                                           BoxCase{"corner", {{14.4, 11.9, 0.5}, {1, 1, 1}, 0}},
                                           BoxCase{"rotated30", {{-9.0, 6.0, 0.5}, {1, 1, 1}, 30}}),
                         [](const auto& info) { return std::string(info.param.name); });

}  // namespace
