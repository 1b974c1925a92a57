// The forward simulation against the exact dilation of a box (DESIGN section 3).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "helpers/mesh_checks.h"
#include "helpers/oracle.h"
#include "helpers/toolpath_stats.h"
#include "nuoffset/machine/machine_profile.h"
#include "nuoffset/mesh/primitives.h"
#include "nuoffset/pipeline/simulate.h"

#include <openvdb/tools/Interpolation.h>

using namespace nuoffset;

namespace {

constexpr double kVoxel = 0.002;  // inches

/// Errors of the predicted mesh against phi = max of the face terms, on faces (farther than
/// 3 voxels plus the shape's reach from every other face plane).
checks::ErrorStats faceErrors(const TriangleMesh& mesh,
                              const std::function<std::array<double, 6>(const Vec3&)>& faces) {
  return checks::toolpathErrors(
      mesh, kVoxel,
      [&](const Vec3& v) {
        auto f = faces(v);
        return *std::max_element(f.begin(), f.end());
      },
      [&](const Vec3& v) {
        auto f = faces(v);
        std::sort(f.begin(), f.end());
        return f[4] < -(3 * kVoxel + 0.016);  // clear of the rounded edges
      });
}

/// Exact signed distance to a (rotated) box (world units, negative inside).
double boxDistance(const oracle::Box& b, const Vec3& p) {
  const auto n = b.normals();
  const Vec3 d = p - b.centre;
  const Vec3 q{std::fabs(dot(d, n[0])) - 0.5 * b.size.x, std::fabs(dot(d, n[2])) - 0.5 * b.size.y,
               std::fabs(d.z) - 0.5 * b.size.z};
  const Vec3 o{std::max(q.x, 0.0), std::max(q.y, 0.0), std::max(q.z, 0.0)};
  return length(o) + std::min(std::max({q.x, q.y, q.z}), 0.0);
}

struct SimCase {
  const char* name;
  oracle::Box box;
};
class DilateOracle : public ::testing::TestWithParam<SimCase> {};

TEST_P(DilateOracle, BoxToolpathGivesExactDilation) {
  const SimCase& c = GetParam();
  const MachineProfile p = loadMachineProfile("viper-pro-like");
  auto shape = makeCureShape(p, false);
  SimulateOptions o;
  o.voxelSize = kVoxel;
  const SimulateResult r =
      simulate(makeBox(c.box.centre, c.box.size, c.box.rotateDegrees), *shape, o);
  const oracle::Machine m = oracle::viperPro();
  const auto s =
      faceErrors(r.predicted, [&](const Vec3& v) { return oracle::boxDilationFaces(m, c.box, v); });
  std::printf("[dilate %s] active %zu, faces: %zu vertices, RMS %.4f, max %.4f voxel\n", c.name,
              r.toolpathGrid->activeVoxelCount(), s.faceVertices, s.faceRms, s.faceMax);
  for (const auto& t : r.timings) std::printf("  %s %.2f s\n", t.stage.c_str(), t.seconds);
  EXPECT_GT(s.faceVertices, 1000u);
  EXPECT_LE(s.faceRms, 0.02);
  EXPECT_LE(s.faceMax, 0.1);
  EXPECT_EQ(checks::watertightOutward(r.predicted), "");
  // Every vertex, edges and corners included, lies within a voxel of the exact dilation:
  // phi_P(p) = min over e in E_p of phi_H(p - e) with the box's exact signed distance,
  // maximised densely over the shape (every 50th vertex).
  double worstAll = 0;
  for (size_t i = 0; i < r.predicted.vertices.size(); i += 50) {
    const Vec3 p = r.predicted.vertices[i];
    const double phi = -oracle::maximizeOverShape(
        m, p, [&](const Vec3& y) { return -boxDistance(c.box, p * 2.0 - y); }, 24);
    if (std::fabs(phi) / kVoxel > worstAll && std::getenv("NUOFFSET_DEBUG"))
      std::printf("    vertex (%.4f %.4f %.4f): exact phi %.3f voxel\n", p.x, p.y, p.z,
                  phi / kVoxel);
    worstAll = std::max(worstAll, std::fabs(phi) / kVoxel);
  }
  std::printf("  every vertex within %.3f voxel of the exact dilation\n", worstAll);
  EXPECT_LE(worstAll, 1.0);
  // The dilation contains the toolpath and reaches at most the shape's extent beyond it.
  const Box3 in = makeBox(c.box.centre, c.box.size, c.box.rotateDegrees).bounds();
  const Box3 out = r.predicted.bounds();
  EXPECT_LT(out.min.z, in.min.z - 0.012);
  EXPECT_GT(out.max.z, in.max.z - 0.5 * kVoxel);
  EXPECT_LT(out.max.z, in.max.z + 0.5 * kVoxel);  // nothing cures above the drawn top
}

INSTANTIATE_TEST_SUITE_P(
    ViperPro, DilateOracle,
    ::testing::Values(SimCase{"centre", {{0, 0, 0.3}, {0.5, 0.5, 0.5}, 0}},
                      SimCase{"corner", {{14.6, 12.1, 0.3}, {0.5, 0.5, 0.5}, 0}},
                      SimCase{"rotated30", {{-9.0, 6.0, 0.3}, {0.5, 0.5, 0.5}, 30}}),
    [](const auto& info) { return std::string(info.param.name); });

// Layered: only planes z_k = k T are drawn. The bottom hangs the cure depth below the lowest
// drawn plane inside H and the top is the highest drawn plane inside H, so a box not aligned
// to the layers comes out stepped; each wall reaches, at height z, as far as the farthest
// slice of the bullets drawn on the planes above z within the cure depth: a sawtooth with
// the layer period (0.7 voxel deep at the corner, where the beam leans 32 degrees; 0.47
// voxel between the rows sampled halfway between planes). The
// sawtooth is discontinuous at each plane, so the walls are checked on the field's zero
// crossings along x and y at voxel rows (exact there: the field is linear across a wall),
// the bottom and top on the mesh.
TEST(DilateLayered, BoxMatchesExactLayeredCure) {
  const MachineProfile p = loadMachineProfile("viper-pro-like");
  auto shape = makeCureShape(p, false);
  const double T = 0.004;
  const double zb = 0.1010, zt = 0.4530;  // H's bottom and top, off the layer planes
  const oracle::Box b{{14.6, 12.1, 0.5 * (zb + zt)}, {0.5, 0.5, zt - zb}, 0};
  SimulateOptions o;
  o.voxelSize = kVoxel;
  o.layerThickness = T;
  const SimulateResult r = simulate(makeBox(b.centre, b.size, 0), *shape, o);
  const double firstDrawn = std::ceil(zb / T) * T, lastDrawn = std::floor(zt / T) * T;
  const oracle::Machine m = oracle::viperPro();
  const double depth = oracle::support(m, b.centre, {0, 0, -1});
  EXPECT_EQ(checks::watertightOutward(r.predicted), "");
  const Box3 got = r.predicted.bounds();
  std::printf("[layered] bottom %.5f (exact %.5f), top %.5f (exact %.5f)\n", got.min.z,
              firstDrawn - depth, got.max.z, lastDrawn);
  EXPECT_NEAR(got.min.z, firstDrawn - depth, 0.1 * kVoxel);
  EXPECT_NEAR(got.max.z, lastDrawn, 0.1 * kVoxel);
  // Against the continuous prediction, the bottom is higher by the gap between H's bottom
  // and the first drawn plane.
  EXPECT_GT(got.min.z, zb - depth + 0.002);

  openvdb::tools::GridSampler<openvdb::FloatGrid, openvdb::tools::BoxSampler> field(
      *r.predictedGrid);
  const auto n = b.normals();
  double worst = 0, deepest = 0;  // deepest: the sawtooth, max - min reach over the rows
  double reachLo[4] = {1, 1, 1, 1}, reachHi[4] = {-1, -1, -1, -1};
  int rows = 0;
  // Voxel rows sit halfway between the layer planes (simulate() shifts the lattice).
  const double z0 = r.predictedGrid->transform().indexToWorld(openvdb::Vec3d(0, 0, 0)).z();
  EXPECT_NEAR(std::fabs(std::remainder(z0, T)), 0.5 * kVoxel, 1e-12);
  for (int iz = int(std::ceil((zb + 0.03) / kVoxel)); iz * kVoxel < zt - 0.03; ++iz) {
    const double z = iz * kVoxel + z0;
    for (int i = 0; i < 4; ++i) {
      const Vec3 v = b.centre + n[i] * (0.5 * b.size.x) + Vec3{0, 0, z - b.centre.z};
      double reach = -1;  // the farthest slice over the layers above
      for (double zk = firstDrawn; zk <= lastDrawn + 1e-9; zk += T)
        if (zk >= z - 1e-9) {
          const double s = oracle::sliceSupport(m, v, n[i], std::max(0.0, zk - z));
          reach = std::max(reach, s);
        }
      // The zero of the field along n[i] (bisection; outward is positive).
      double lo = -0.01, hi = 0.02;
      for (int it = 0; it < 50; ++it) {
        const double t = 0.5 * (lo + hi);
        const Vec3 q = v + n[i] * t;
        (field.wsSample(openvdb::Vec3d(q.x, q.y, q.z)) > 0 ? hi : lo) = t;
      }
      worst = std::max(worst, std::fabs(lo - reach) / kVoxel);
      reachLo[i] = std::min(reachLo[i], reach);
      reachHi[i] = std::max(reachHi[i], reach);
      deepest = std::max(deepest, reachHi[i] - reachLo[i]);
      ++rows;
    }
  }
  std::printf("[layered] walls: %d rows, max error %.4f voxel, sawtooth up to %.3f voxel\n", rows,
              worst, deepest / kVoxel);
  EXPECT_GT(rows, 400);
  EXPECT_LE(worst, 0.1);
  EXPECT_GT(deepest, 0.3 * kVoxel);  // the steps are really there
}

}  // namespace
