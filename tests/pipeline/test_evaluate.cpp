// The accuracy report against the support formula: the uniform-compensation error is
// sigma_true - sigma_centre on every face, and the location-dependent compensation removes it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "helpers/oracle.h"
#include "nuoffset/machine/machine_profile.h"
#include "nuoffset/mesh/primitives.h"
#include "nuoffset/mesh/surface_samples.h"
#include "nuoffset/pipeline/evaluate.h"
#include "nuoffset/pipeline/simulate.h"
#include "nuoffset/volume/probe.h"

using namespace nuoffset;

namespace {

constexpr double kVoxel = 0.004;  // inches: 0.1 voxel = 0.0004 in

EvaluateResult evaluateBox(const oracle::Box& box) {
  static const MachineProfile p = loadMachineProfile("viper-pro-like");
  auto galvo = makeCureShape(p, false), uniform = makeCureShape(p, true);
  EvaluateOptions o;
  o.compensate.voxelSize = kVoxel;
  return evaluate(makeBox(box.centre, box.size, box.rotateDegrees), *galvo, *uniform, o);
}

/// Largest |deviation - expected| (voxels) over face samples (outside the edge zone).
template <class Expected>
double worstAgainst(const EvaluateResult& r, const std::vector<double>& dev, Expected expected,
                    size_t& used) {
  double worst = 0;
  used = 0;
  for (size_t i = 0; i < r.samples.size(); ++i) {
    if (r.sampleInEdgeZone[i]) continue;
    if (std::isnan(dev[i])) return HUGE_VAL;  // no predicted surface near this sample
    worst = std::max(worst, std::fabs(dev[i] - expected(r.samples[i])) / kVoxel);
    ++used;
  }
  return worst;
}

TEST(Evaluate, UniformErrorAtCornerIsSupportDifference) {
  // A 1 in cube in the viper-pro-like corner (x to 15, y to 12.5).
  const oracle::Box box{{14.5, 12.0, 0.5}, {1, 1, 1}, 0};
  const EvaluateResult r = evaluateBox(box);
  oracle::Machine truth = oracle::viperPro(), centre = oracle::viperPro();
  centre.uniform = true;
  size_t used = 0;
  const double worstUniform = worstAgainst(
      r, r.uniform.sampleDeviation,
      [&](const SurfacePoint& s) {
        return oracle::support(truth, s.position, s.normal) -
               oracle::support(centre, s.position, s.normal);
      },
      used);
  const auto& d = r.uniform.deviation.directions;
  std::printf(
      "uniform at the corner: +x %+.5f, -x %+.5f, +y %+.5f, -y %+.5f, bottom %+.5f, "
      "top %+.5f in; worst vs formula %.3f voxel over %zu samples\n",
      d.at("+x").mean, d.at("-x").mean, d.at("+y").mean, d.at("-y").mean, d.at("-z").mean,
      d.at("+z").mean, worstUniform, used);
  EXPECT_GT(used, 50000u);
  EXPECT_LE(worstUniform, 0.1);
  // The example figures, as a sanity check on the formula itself.
  EXPECT_NEAR(d.at("+x").mean, 0.0027, 0.0003);
  EXPECT_NEAR(d.at("-z").mean, -0.0021, 0.0003);
  EXPECT_EQ(r.uniform.unresolved, 0u);
  // The compensated part has no face error to speak of.
  const double worstCompensated = worstAgainst(
      r, r.compensated.sampleDeviation, [](const SurfacePoint&) { return 0.0; }, used);
  std::printf("compensated at the corner: max |deviation| %.3f voxel\n", worstCompensated);
  EXPECT_LE(worstCompensated, 0.1);
  EXPECT_LE(r.compensated.deviation.faces.maxAbs, 0.1 * kVoxel);
  EXPECT_GT(r.uniform.deviation.faces.maxAbs, 5 * r.compensated.deviation.faces.maxAbs);
  // The toolpath offsets are the supports themselves.
  EXPECT_NEAR(r.compensated.offset.directions.at("+z").mean, 0.0, 0.1 * kVoxel);
  EXPECT_NEAR(r.uniform.offset.directions.at("+x").mean, 0.005, 0.1 * kVoxel);
  // The edge zone is reported on its own and shows the (physical) rounding.
  EXPECT_GT(r.compensated.deviation.edgeZone.count, 0u);
  EXPECT_LT(r.compensated.deviation.edgeZone.min, -kVoxel);
}

struct Place {
  const char* name;
  oracle::Box box;
};
class EvaluateCompensated : public ::testing::TestWithParam<Place> {};

TEST_P(EvaluateCompensated, FaceDeviationWithinATenthOfAVoxel) {
  const EvaluateResult r = evaluateBox(GetParam().box);
  size_t used = 0;
  const double worst = worstAgainst(
      r, r.compensated.sampleDeviation, [](const SurfacePoint&) { return 0.0; }, used);
  std::printf("[%s] compensated max |deviation| %.3f voxel (uniform %.5f in) over %zu samples\n",
              GetParam().name, worst, r.uniform.deviation.faces.maxAbs, used);
  EXPECT_GT(used, 10000u);
  EXPECT_LE(worst, 0.1);
  EXPECT_EQ(r.compensated.unresolved, 0u);
}

INSTANTIATE_TEST_SUITE_P(
    ViperPro, EvaluateCompensated,
    ::testing::Values(Place{"centre", {{0, 0, 0.3}, {0.6, 0.6, 0.6}, 0}},
                      Place{"corner_low_left", {{-14.6, -12.1, 0.3}, {0.6, 0.6, 0.6}, 0}},
                      Place{"edge_mid_x", {{14.6, 0, 0.3}, {0.6, 0.6, 0.6}, 0}},
                      Place{"edge_mid_y", {{0, -12.1, 0.3}, {0.6, 0.6, 0.6}, 0}},
                      Place{"rotated30", {{-9, 6, 0.3}, {0.6, 0.6, 0.6}, 30}}),
    [](const auto& info) { return std::string(info.param.name); });

}  // namespace

TEST(Evaluate, SimulatingTheCompensationEqualsSimulatingTheWidenedField) {
  // simulateCompensation extends the erosion's field from the part's level set (estimates
  // where the erosion settled); simulateLevelSet widens it by fast sweeping (a distance
  // field). The predicted zero sets must agree: only values below the half-width decide it.
  static const MachineProfile p = loadMachineProfile("viper-pro-like");
  auto galvo = makeCureShape(p, false), uniform = makeCureShape(p, true);
  const TriangleMesh part = makeBox({14.4, 11.9, 0.4}, {0.8, 0.8, 0.8});
  CompensateOptions co;
  co.voxelSize = kVoxel;
  co.keepGrids = false;
  co.keepToolpathField = true;
  co.extraExteriorBand = 3;
  CompensateResult r = compensate(part, *uniform, co);  // its prediction is off the part
  SimulateOptions so;
  so.voxelSize = kVoxel;
  so.extractMesh = false;
  const SimulateResult wide = simulateLevelSet(*r.toolpathField, *galvo, so);
  const SimulateResult fast = simulateCompensation(r, *galvo, so);
  EXPECT_FALSE(r.toolpathField);  // consumed
  std::vector<Vec3> points, normals;
  for (const SurfacePoint& s : sampleSurface(part, kVoxel, 200000)) {
    points.push_back(s.position);
    normals.push_back(s.normal);
  }
  const auto a = zeroCrossingsAlong(*wide.predictedGrid, points, normals, 4 * kVoxel);
  const auto b = zeroCrossingsAlong(*fast.predictedGrid, points, normals, 4 * kVoxel);
  const double zone = galvo->at({14.4, 11.9, 0}).extent() + 2 * kVoxel;
  const std::vector<double> edge =
      distanceToConvexEdges(part, sampleSurface(part, kVoxel, 200000), zone);
  double worst = 0, largest = 0, lowEdge = 0, highEdge = 0;
  size_t both = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(std::isnan(a[i]), std::isnan(b[i])) << "sample " << i;
    if (std::isnan(a[i])) continue;
    const double d = (b[i] - a[i]) / kVoxel;
    if (edge[i] < zone) {
      lowEdge = std::min(lowEdge, d), highEdge = std::max(highEdge, d);
      continue;
    }
    ++both;
    worst = std::max(worst, std::fabs(d));
    largest = std::max(largest, std::fabs(a[i]) / kVoxel);
  }
  std::printf(
      "[simulate the compensation] %zu face samples: predicted surfaces differ by at most %.4f "
      "voxel (prediction up to %.2f voxel off the part); edge zone: %+.4f to %+.4f voxel\n",
      both, worst, largest, lowEdge, highEdge);
  EXPECT_GT(both, 10000u);
  EXPECT_GT(largest, 0.4);  // the uniform toolpath's prediction is visibly off the part
  EXPECT_LE(worst, 0.01);
  // At the rounded edges the dilation's maximiser decides, and the two fields guide it along
  // different paths: measured -0.02 to +0.17 voxel (a larger prediction is a deeper minimum
  // found, so the extended field does better where they differ most).
  EXPECT_GE(lowEdge, -0.05);
  EXPECT_LE(highEdge, 0.3);
}
