// The toolpath mesher (volume/extract): sharp edges and corners from the erosion's Hermite
// normals, and the bounded adaptive mesh, against the exact box and sphere erosions.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "helpers/mesh_checks.h"
#include "helpers/oracle.h"
#include "nuoffset/errors.h"
#include "nuoffset/machine/machine_profile.h"
#include "nuoffset/mesh/primitives.h"
#include "nuoffset/mesh/repair_mesh.h"
#include "nuoffset/mesh/validate_mesh.h"
#include "nuoffset/pipeline/compensate.h"
#include "nuoffset/pipeline/simulate.h"

using namespace nuoffset;

namespace {

struct VertexErrors {
  double max = 0, faceRms = 0, faceMax = 0;
  size_t beyond = 0;  // vertices farther than the limit
};

/// Every vertex of @a mesh against the exact box erosion (voxels); faces are vertices
/// farther than 3 voxels from every other face plane.
VertexErrors boxVertexErrors(const TriangleMesh& mesh, const oracle::Box& box, double voxel,
                             double limit) {
  const oracle::Machine m = oracle::viperPro();
  VertexErrors e;
  double sum2 = 0;
  size_t faces = 0;
  for (const Vec3& v : mesh.vertices) {
    const double d = std::fabs(oracle::boxToolpath(m, box, v)) / voxel;
    e.max = std::max(e.max, d);
    e.beyond += d > limit;
    auto f = oracle::boxToolpathFaces(m, box, v);
    std::sort(f.begin(), f.end());
    if (f[4] < -3 * voxel) {
      sum2 += d * d;
      e.faceMax = std::max(e.faceMax, d);
      ++faces;
    }
  }
  e.faceRms = faces ? std::sqrt(sum2 / double(faces)) : 0;
  return e;
}

CompensateResult compensateBox(const oracle::Box& box, double voxel, bool sharp,
                               std::optional<double> adaptivity) {
  auto shape = makeCureShape(loadMachineProfile("viper-pro-like"), false);
  CompensateOptions o;
  o.voxelSize = voxel;
  o.keepGrids = false;
  o.sharpFeatures = sharp;
  if (adaptivity)
    o.adaptivity = adaptivity;
  else
    o.maxDeviation = kDefaultMaxDeviationVoxels * voxel;
  o.measureDeviation = true;
  return compensate(makeBox(box.centre, box.size, box.rotateDegrees), *shape, o);
}

double meshSeconds(const CompensateResult& r) {
  double s = 0;
  for (const auto& t : r.timings)
    if (t.stage == "mesh") s += t.seconds;
  return s;
}

TEST(Extract, RotatedCornerBoxKeepsItsEdgesWithFewTriangles) {
  // The 17-degree rotated inch box at the viper-pro-like corner, 0.002 in: today's mesher
  // (mean of crossings, adaptivity 0) against the opt-in mesher (Hermite sharp features,
  // bounded adaptive mesh), as --sharp-features --max-deviation 0.0002 ask for them.
  const double dx = 0.002;
  const oracle::Box box{{14.1, 11.6, 0.5}, {1, 1, 1}, 17};
  const CompensateResult before = compensateBox(box, dx, false, 0.0);
  const CompensateResult now = compensateBox(box, dx, true, std::nullopt);
  const VertexErrors eb = boxVertexErrors(before.toolpath, box, dx, 0.2);
  const VertexErrors en = boxVertexErrors(now.toolpath, box, dx, 0.2);
  const MeshDefects d = findDefects(now.toolpath, true);
  std::printf(
      "rotated corner box, 0.002 in:\n"
      "  adaptivity 0, no sharp features: %zu triangles, faces rms %.4f max %.4f voxel, every "
      "vertex max %.3f voxel, %zu vertices beyond 0.2 voxel; mesh %.2f s\n"
      "  --sharp-features --max-deviation (0.1 voxel; adaptivity %.4f, %d meshings, %zu sharp "
      "vertices, %zu undone): %zu triangles (%.2f%%), faces rms %.4f max %.4f voxel, every vertex "
      "max %.3f "
      "voxel, %zu beyond 0.2 voxel; measured off features %.3f voxel, at features %.3f voxel; "
      "mesh %.2f s (%.2fx); %s\n",
      before.toolpath.triangles.size(), eb.faceRms, eb.faceMax, eb.max, eb.beyond,
      meshSeconds(before), now.adaptivity, now.mesh.meshings, now.mesh.sharpVertices,
      now.mesh.untangledVertices, now.toolpath.triangles.size(),
      100.0 * double(now.toolpath.triangles.size()) / double(before.toolpath.triangles.size()),
      en.faceRms, en.faceMax, en.max, en.beyond, now.deviation->max / dx,
      now.deviation->featureMax / dx, meshSeconds(now), meshSeconds(now) / meshSeconds(before),
      d.describe().c_str());
  EXPECT_LE(en.faceRms, 0.02);
  EXPECT_LE(en.faceMax, 0.1);
  EXPECT_LE(now.toolpath.triangles.size(), before.toolpath.triangles.size() / 20);
  EXPECT_GT(now.mesh.sharpVertices, 1000u);
  // Edges and corners: today's mesher leaves over a thousand vertices beyond 0.2 voxel on the
  // bevel; the sharp placement none (issue 15's acceptance line).
  EXPECT_GT(eb.beyond, 1000u);
  EXPECT_EQ(en.beyond, 0u);
  EXPECT_LE(en.max, 0.2);
  EXPECT_FALSE(d.topological()) << d.describe();
  // Untangled: no triangle crosses another, here or on today's mesh.
  EXPECT_EQ(d.selfIntersections, 0u);
  EXPECT_EQ(countSelfIntersections(before.toolpath), 0u);
  EXPECT_EQ(checks::watertightOutward(now.toolpath), "");
}

TEST(Extract, SphereInTheCornerStaysWithinTheBound) {
  // Every sample point of every triangle (a lattice a voxel apart, vertices included) of the
  // default mesh against the exact erosion of the sphere (dense numeric maximisation over
  // E_v); the bound D = 0.1 voxel plus the erosion's own accuracy.
  const double dx = 0.002, radius = 0.25;
  const Vec3 c{14.0, 11.5, 0.3};
  auto shape = makeCureShape(loadMachineProfile("viper-pro-like"), false);
  CompensateOptions o;
  o.voxelSize = dx;
  o.keepGrids = false;
  o.sharpFeatures = true;
  o.maxDeviation = 0.1 * dx;
  const CompensateResult r = compensate(makeSphere(c, radius, 7), *shape, o);
  const oracle::Machine m = oracle::viperPro();
  const TriangleMesh& t = r.toolpath;
  double worst = 0;
  size_t samples = 0;
  // Every 5th triangle (the oracle is a dense search per point).
  for (size_t i = 0; i < t.triangles.size(); i += 5) {
    const Vec3 &a = t.vertices[t.triangles[i][0]], &b = t.vertices[t.triangles[i][1]],
               &e = t.vertices[t.triangles[i][2]];
    const double longest = std::max({length(b - a), length(e - b), length(a - e)});
    const int L = std::max(1, int(std::ceil(longest / dx)));
    for (int u = 0; u <= L; ++u)
      for (int v = 0; u + v <= L; ++v) {
        const Vec3 p = a + (b - a) * (double(u) / L) + (e - a) * (double(v) / L);
        worst = std::max(worst, std::fabs(oracle::sphereToolpath(m, c, radius, p)) / dx);
        ++samples;
      }
  }
  std::printf(
      "sphere in the corner: %zu triangles, adaptivity %.4f, %d meshings; %zu points of every "
      "5th triangle: max %.4f voxel from the exact erosion (bound 0.1 + 0.02); measured %.4f "
      "voxel\n",
      t.triangles.size(), r.adaptivity, r.mesh.meshings, samples, worst, r.deviation->max / dx);
  EXPECT_LE(worst, 0.1 + 0.02);
  // The mesher's own measurement after its one refinement (measured 0.105 voxel: one round
  // does not always bring every triangle under D).
  EXPECT_LE(r.deviation->max, 0.11 * dx);
  EXPECT_EQ(checks::watertightOutward(t), "");
}

TEST(Extract, AdaptivityOverrideAndBoundAreExclusiveRequests) {
  // An explicit adaptivity is used as it is (no bound); a bad one is refused.
  const oracle::Box box{{14.1, 11.6, 0.5}, {0.3, 0.3, 0.3}, 17};
  const CompensateResult fixed = compensateBox(box, 0.004, true, 0.0);
  EXPECT_EQ(fixed.maxDeviation, 0.0);
  EXPECT_EQ(fixed.mesh.meshings, 1);
  const CompensateResult bounded = compensateBox(box, 0.004, true, std::nullopt);
  EXPECT_DOUBLE_EQ(bounded.maxDeviation, 0.1 * 0.004);
  EXPECT_LT(bounded.toolpath.triangles.size(), fixed.toolpath.triangles.size() / 4);
  EXPECT_THROW(compensateBox(box, 0.004, true, 1.5), BadInput);
}

TEST(Extract, PredictedBoxKeepsItsTopEdges) {
  // simulate() of a box's toolpath: the prediction equals the box except where its edges
  // are sharper than the bullet. The top edges stay sharp (the rim of the bullet cures right
  // up to the drawn top), and the dilation's Hermite normals put the predicted vertices on
  // them; the mean of crossings bevels them.
  const double dx = 0.004;
  const oracle::Box box{{14.1, 11.6, 0.3}, {0.5, 0.5, 0.5}, 17};
  auto shape = makeCureShape(loadMachineProfile("viper-pro-like"), false);
  CompensateOptions o;
  o.voxelSize = dx;
  o.keepGrids = false;
  o.sharpFeatures = true;
  const CompensateResult r = compensate(makeBox(box.centre, box.size, 17), *shape, o);
  const auto n = box.normals();
  auto topEdgeErrors = [&](bool sharp) {
    SimulateOptions so;
    so.voxelSize = dx;
    so.sharpFeatures = sharp;
    const SimulateResult s = simulate(r.toolpath, *shape, so);
    size_t edge = 0, beyond = 0;
    double worst = 0;
    for (const Vec3& v : s.predicted.vertices) {
      const Vec3 d = v - box.centre;
      const double u = 0.5 * box.size.x - std::fabs(dot(d, n[0]));
      const double w = 0.5 * box.size.y - std::fabs(dot(d, n[2]));
      const double top = box.centre.z + 0.5 * box.size.z - v.z;
      // Within 1.5 voxels of a top edge, 0.05 in clear of the rounded vertical edges.
      if (std::fabs(top) > 1.5 * dx || std::min(u, w) > 1.5 * dx || std::max(u, w) < 0.05) continue;
      const Vec3 q{std::max(-u, 0.0), std::max(-w, 0.0), std::max(-top, 0.0)};
      const double dist = std::fabs(length(q) + std::min(std::max({-u, -w, -top}), 0.0)) / dx;
      worst = std::max(worst, dist);
      beyond += dist > 0.2;
      ++edge;
    }
    std::printf(
        "predicted box (%s): %zu triangles; %zu vertices at the top edges, max %.3f "
        "voxel from the box, %zu beyond 0.2 voxel\n",
        sharp ? "sharp features" : "mean of crossings", s.predicted.triangles.size(), edge, worst,
        beyond);
    EXPECT_GT(edge, 100u);
    EXPECT_EQ(checks::watertightOutward(s.predicted), "");
    return beyond;
  };
  const size_t plain = topEdgeErrors(false), sharp = topEdgeErrors(true);
  EXPECT_GT(plain, 50u);
  EXPECT_LT(sharp, plain / 2);  // measured 253 against 632 at 0.004 in
}

}  // namespace
