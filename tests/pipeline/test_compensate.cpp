// Whole-pipeline properties: centre/uniform agreement, the paper check, the sphere oracle,
// output mesh invariants, thin walls, the tolerance rule.
#include <gtest/gtest.h>

#include <openvdb/tools/LevelSetMeasure.h>

#include <algorithm>

#include "helpers/mesh_checks.h"
#include "helpers/oracle.h"
#include "helpers/toolpath_stats.h"
#include "nuoffset/errors.h"
#include "nuoffset/machine/machine_profile.h"
#include "nuoffset/mesh/primitives.h"
#include "nuoffset/pipeline/compensate.h"

using namespace nuoffset;

namespace {

const MachineProfile& viperPro() {
  static const MachineProfile p = loadMachineProfile("viper-pro-like");
  return p;
}

CompensateResult run(const TriangleMesh& part, bool uniform, double voxel, bool keep = false) {
  auto shape = makeCureShape(viperPro(), uniform);
  CompensateOptions o;
  o.voxelSize = voxel;
  o.keepGrids = keep;
  return compensate(part, *shape, o);
}

TEST(Compensate, PlatformCentreUniformMatchesGalvo) {
  const double dx = 0.002;
  const oracle::Box box{{0, 0, 0.25}, {0.5, 0.5, 0.5}, 0};
  const TriangleMesh part = makeBox(box.centre, box.size);
  const CompensateResult g = run(part, false, dx), u = run(part, true, dx);
  // Same mesher on two fields that differ by the shape's variation near the centre only.
  ASSERT_EQ(g.toolpath.vertices.size(), u.toolpath.vertices.size());
  double maxDiff = 0;
  for (size_t i = 0; i < g.toolpath.vertices.size(); ++i)
    maxDiff = std::max(maxDiff, length(g.toolpath.vertices[i] - u.toolpath.vertices[i]) / dx);
  std::printf("centre: galvo vs uniform max vertex difference %.5f voxel\n", maxDiff);
  EXPECT_LE(maxDiff, 0.01);
  // Walls move in by a, the bottom rises by c, the top stays.
  const Box3 b = u.toolpath.bounds();
  EXPECT_NEAR(b.min.z, 0.015, 0.02 * dx);
  EXPECT_NEAR(b.max.z, 0.5, 0.02 * dx);
  EXPECT_NEAR(b.min.x, -0.25 + 0.005, 0.02 * dx);
  EXPECT_NEAR(b.max.y, 0.25 - 0.005, 0.02 * dx);
}

TEST(Compensate, PaperCheckCornerCubeBottom) {
  // 4 x 4 x 1 in cube at the viper-pro-like corner (x 11..15, y 8.5..12.5), 0.002 in voxels.
  const double dx = 0.002;
  const oracle::Box box{{13, 10.5, 0.5}, {4, 4, 1}, 0};
  const CompensateResult r = run(makeBox(box.centre, box.size), false, dx);
  const oracle::Machine m = oracle::viperPro();
  double lo = HUGE_VAL, hi = -HUGE_VAL, worst = 0;
  for (const Vec3& v : r.toolpath.vertices) {
    if (v.z > 0.5) continue;
    auto f = oracle::boxToolpathFaces(m, box, v);
    if (std::fabs(f[5]) > dx) continue;  // not on the bottom
    bool nearOther = false;
    for (int i = 0; i < 5; ++i) nearOther |= f[i] > -3 * dx;
    if (nearOther) continue;
    lo = std::min(lo, v.z), hi = std::max(hi, v.z);
    worst = std::max(worst, std::fabs(v.z - oracle::support(m, v, {0, 0, -1})) / dx);
  }
  std::printf(
      "paper check: bottom rises %.5f .. %.5f in (seed: 0.0122 .. 0.0132; formula "
      "0.0129 .. 0.0138); worst deviation from the formula %.4f voxel; %zu active voxels\n",
      lo, hi, worst, r.partActiveVoxels);
  for (const auto& t : r.timings) std::printf("  %s %.2f s\n", t.stage.c_str(), t.seconds);
  EXPECT_GE(lo, 0.0129 - 0.00005);
  EXPECT_LE(hi, 0.0138 + 0.00005);
  EXPECT_NEAR(lo, oracle::support(m, {15, 12.5, 0}, {0, 0, -1}), 0.1 * dx);
  EXPECT_NEAR(hi, oracle::support(m, {11, 8.5, 0}, {0, 0, -1}), 0.1 * dx);
  EXPECT_LE(worst, 0.1);
}

TEST(Compensate, SphereInCornerMatchesNumericErosion) {
  const double dx = 0.002, radius = 0.25;
  const Vec3 c{14.0, 11.5, 0.3};
  const CompensateResult r = run(makeSphere(c, radius, 7), false, dx);
  const oracle::Machine m = oracle::viperPro();
  TriangleMesh sample;
  for (size_t i = 0; i < r.toolpath.vertices.size(); i += 7)
    sample.vertices.push_back(r.toolpath.vertices[i]);
  const auto s = checks::toolpathErrors(
      sample, dx, [&](const Vec3& v) { return oracle::sphereToolpath(m, c, radius, v); },
      [](const Vec3&) { return true; });
  std::printf("sphere: %zu vertices checked, RMS %.4f, max %.4f voxel\n", s.faceVertices, s.faceRms,
              s.faceMax);
  EXPECT_LE(s.faceRms, 0.02);
  EXPECT_LE(s.faceMax, 0.1);
  EXPECT_EQ(checks::watertightOutward(r.toolpath), "");
}

TEST(Compensate, OutputMeshIsClosedOutwardWithTheLevelSetVolume) {
  const double dx = 0.002;
  const CompensateResult r = run(makeFrame({12, 9, 0.2}, {1, 0.8, 0.4}, 0.4), false, dx, true);
  EXPECT_EQ(checks::watertightOutward(r.toolpath), "");
  const double meshVolume = r.toolpath.signedVolume();
  // Volume of { phi <= 0 }: every voxel counts the fraction clamp(1/2 - phi/dx, 0, 1), exact
  // for planes; deep inside voxels are inactive tiles/voxels at -background and count fully.
  double lsVolume = 0;
  for (auto it = r.toolpathGrid->tree().cbeginValueAll(); it; ++it) {
    const double f = std::clamp(0.5 - double(*it) / dx, 0.0, 1.0);
    lsVolume += f * double(it.getVoxelCount());
  }
  lsVolume *= dx * dx * dx;
  std::printf("frame: OpenVDB levelSetVolume %.6f\n",
              openvdb::tools::levelSetVolume(*r.toolpathGrid));
  std::printf("frame: mesh volume %.6f, level-set volume %.6f in^3 (%.3f%%)\n", meshVolume,
              lsVolume, 100 * (meshVolume / lsVolume - 1));
  EXPECT_NEAR(meshVolume / lsVolume, 1.0, 0.005);
  EXPECT_EQ(analyzeTopology(r.toolpath).components, 1u);
  // The erosion computes a 2-voxel band; the grid handed out has the requested 3 voxels.
  EXPECT_EQ(r.halfWidth, 2.0);
  EXPECT_FLOAT_EQ(r.toolpathGrid->background(), float(3 * dx));
  double widest = 0;
  for (auto it = r.toolpathGrid->tree().cbeginValueOn(); it; ++it)
    widest = std::max(widest, std::fabs(double(*it)) / dx);
  EXPECT_GT(widest, 2.5);
  EXPECT_LT(widest, 3.0);
  ASSERT_TRUE(r.compensation);
  EXPECT_EQ(r.compensation->getName(), "compensation");
}

TEST(Compensate, AdaptiveMeshIsStillWatertight) {
  auto shape = makeCureShape(viperPro(), false);
  CompensateOptions o;
  o.voxelSize = 0.004;
  o.adaptivity = 0.5;
  o.keepGrids = false;
  const CompensateResult r = compensate(makeFrame({-5, 3, 0.2}, {1, 0.8, 0.4}, 0.4), *shape, o);
  EXPECT_EQ(checks::watertightOutward(r.toolpath), "");
  const CompensateResult r0 = run(makeFrame({-5, 3, 0.2}, {1, 0.8, 0.4}, 0.4), false, 0.004);
  EXPECT_LT(r.toolpath.triangles.size(), r0.toolpath.triangles.size());
  EXPECT_NEAR(r.toolpath.signedVolume() / r0.toolpath.signedVolume(), 1.0, 0.005);
}

TEST(Compensate, WallThinnerThanTheBeamDisappearsCleanly) {
  // A base plate with a 0.008 in fin on top: the fin is thinner than 2a = 0.010 in.
  const double dx = 0.001;
  TriangleMesh part = makeBox({0, 0, 0.05}, {0.4, 0.4, 0.1});
  const TriangleMesh fin = makeBox({0, 0, 0.2}, {0.008, 0.3, 0.2});
  // Join the two into one closed solid by voxel union: compensate each is not the point; the
  // union level set is built by meshing both shells (meshToVolume unions shells).
  checks::appendMesh(part, fin);
  const CompensateResult r = run(part, false, dx);
  EXPECT_EQ(checks::watertightOutward(r.toolpath), "");
  const Box3 b = r.toolpath.bounds();
  std::printf("thin fin: toolpath top at z = %.4f (base top 0.1), %zu shells\n", b.max.z,
              analyzeTopology(r.toolpath).components);
  EXPECT_LE(b.max.z, 0.1 + 0.5 * dx);  // nothing of the fin is left, not even a sliver
  EXPECT_EQ(analyzeTopology(r.toolpath).components, 1u);
}

TEST(Compensate, ToleranceRulePicksAVoxelThatMeetsIt) {
  const LocalShape centre = UniformShape({0.005, 0.005, 0.015}).at({0, 0, 0});
  EXPECT_DOUBLE_EQ(voxelSizeForTolerance(0.003, centre), 0.0025);  // capped at a / 2
  EXPECT_DOUBLE_EQ(voxelSizeForTolerance(0.0015, centre), 0.0015);
  EXPECT_THROW(voxelSizeForTolerance(-1, centre), BadInput);
  // The promise: every vertex within the tolerance of the exact toolpath.
  const double eps = 0.003;
  const oracle::Box box{{9, -7, 0.25}, {0.5, 0.5, 0.5}, 20};
  auto shape = makeCureShape(viperPro(), false);
  CompensateOptions o;
  o.tolerance = eps;
  o.keepGrids = false;
  const CompensateResult r =
      compensate(makeBox(box.centre, box.size, box.rotateDegrees), *shape, o);
  EXPECT_DOUBLE_EQ(r.voxelSize, 0.0025);
  double worst = 0;
  for (const Vec3& v : r.toolpath.vertices)
    worst = std::max(worst, std::fabs(oracle::boxToolpath(oracle::viperPro(), box, v)));
  std::printf("tolerance %.4f: voxel %.4f, worst vertex %.5f in\n", eps, r.voxelSize, worst);
  EXPECT_LE(worst, eps);
}

TEST(Compensate, MemoryIsEstimatedAndRefusedBeforeAllocation) {
  auto shape = makeCureShape(viperPro(), false);
  CompensateOptions o;
  o.voxelSize = 0.0001;
  o.memoryBudget = size_t(1) << 30;
  try {
    compensate(makeBox({0, 0, 0.5}, {4, 4, 1}), *shape, o);
    FAIL();
  } catch (const ResourceLimit& e) {
    EXPECT_NE(std::string(e.what()).find("GiB"), std::string::npos);
  }
}

}  // namespace

TEST(Compensate, MeasuredDeviationOfTheToolpathMeshAtTheCorner) {
  // The rotated box at the corner: faces lie on the field's zero set (projected vertices),
  // convex edges are bevelled by the mesher (no sharp features yet), so the maximum is set
  // there and the RMS by the faces.
  auto shape = makeCureShape(viperPro(), false);
  CompensateOptions o;
  o.voxelSize = 0.004;
  o.keepGrids = false;
  o.measureDeviation = true;
  const CompensateResult r = compensate(makeBox({14.2, 11.7, 0.3}, {0.6, 0.6, 0.6}, 17), *shape, o);
  ASSERT_TRUE(r.deviation);
  const MeshDeviation& d = *r.deviation;
  std::printf(
      "rotated corner box: %zu triangles, deviation max %.3f voxel, rms %.4f voxel, "
      "%zu samples\n",
      r.toolpath.triangles.size(), d.max / o.voxelSize, d.rms / o.voxelSize, d.samples);
  EXPECT_GE(d.samples, r.toolpath.vertices.size() + r.toolpath.triangles.size());
  EXPECT_LE(d.rms, 0.02 * o.voxelSize);
  EXPECT_LE(d.max, 0.5 * o.voxelSize);
  EXPECT_GT(d.max, 0.05 * o.voxelSize) << "the bevelled edges are seen";
  CompensateOptions plain = o;
  plain.measureDeviation = false;
  EXPECT_FALSE(
      compensate(makeBox({14.2, 11.7, 0.3}, {0.6, 0.6, 0.6}, 17), *shape, plain).deviation);
}
