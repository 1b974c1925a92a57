// The erosion's maximum of phi_F over v + E_v against brute force, on faceted parts at the
// platform corner: phi_F has kinks everywhere (facet creases, edges, the medial axis of a
// plate thinner than the cure depth), so the field over E_v has several local maxima and the
// kernel's seeds and its propagation of neighbours' optima decide whether it finds the global
// one. The faceted parts compare only voxels the kernel computed exactly; the gap under a
// plate compares every voxel above it, settled ones included.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "helpers/mesh_checks.h"
#include "nuoffset/machine/machine_profile.h"
#include "nuoffset/mesh/primitives.h"
#include "nuoffset/pipeline/compensate.h"
#include "nuoffset/volume/erode.h"
#include "nuoffset/volume/voxelize.h"

using namespace nuoffset;

namespace {

constexpr double kVoxel = 0.002;  // inches

/// Trilinear value of @a acc's grid at index-space point @a p, in voxel units (world values
/// divided by @a dx): the field the kernel maximises, tiles and background included.
double trilinear(const openvdb::FloatGrid::ConstAccessor& acc, const Vec3& p, double dx) {
  const int i = int(std::floor(p.x)), j = int(std::floor(p.y)), k = int(std::floor(p.z));
  const double fx = p.x - i, fy = p.y - j, fz = p.z - k;
  double v = 0;
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b)
      for (int c = 0; c < 2; ++c) {
        const double w = (a ? fx : 1 - fx) * (b ? fy : 1 - fy) * (c ? fz : 1 - fz);
        v += w * acc.getValue(openvdb::Coord(i + a, j + b, k + c));
      }
  return v / dx;
}

/// @a m rotated by @a degrees about the x axis through @a centre.
TriangleMesh rotatedAboutX(TriangleMesh m, const Vec3& centre, double degrees) {
  const double c = std::cos(degrees * M_PI / 180), s = std::sin(degrees * M_PI / 180);
  for (Vec3& v : m.vertices) {
    const Vec3 d = v - centre;
    v = centre + Vec3{d.x, c * d.y - s * d.z, s * d.y + c * d.z};
  }
  return m;
}

struct BruteStats {
  size_t voxels = 0;
  double lowest = 0;   ///< min of (kernel - brute force), voxel units: < 0 is a missed maximum
  double highest = 0;  ///< max of (kernel - brute force): the brute force's sampling error
  size_t missed = 0;   ///< voxels more than 0.05 voxel below the brute force
  double deficit = 0;  ///< mean of max(0, brute force - kernel), voxel units
};

/// A part's level set and its erosion, as compensate makes them (viper-pro-like, kVoxel).
struct Erosion {
  std::unique_ptr<CureShape> shape;
  double halfWidth = 0;  ///< voxels
  openvdb::FloatGrid::Ptr part, eroded;
};

Erosion erodeAsCompensateDoes(const TriangleMesh& mesh) {
  initializeOpenVdb();
  Erosion e;
  e.shape = makeCureShape(loadMachineProfile("viper-pro-like"), false);
  e.halfWidth = erosionHalfWidth(CompensateOptions{}.halfWidth);
  const BandWidths band = partBandFor(*e.shape, mesh, kVoxel, e.halfWidth);
  e.part = voxelizeMesh(mesh, kVoxel, band);
  MorphologyOptions eo;
  eo.halfWidth = e.halfWidth;
  eo.interiorBand = band.interior;
  e.eroded = erodeByCureShape(*e.part, *e.shape, eo);
  return e;
}

/// The largest value (voxel units) of @a e's part field over dense samples of voxel @a c's
/// E_v: its boundary and a half-size copy.
double bruteForceMaximum(const Erosion& e, const openvdb::FloatGrid::ConstAccessor& acc,
                         const openvdb::Coord& c) {
  const openvdb::Vec3d w = e.part->transform().indexToWorld(c);
  const LocalShape E = e.shape->at({w.x(), w.y(), w.z()}).scaled(1 / kVoxel);
  const Vec3 v(c.x(), c.y(), c.z());
  double brute = -HUGE_VAL;
  for (const Vec3& u : E.boundarySamples(32, 128))
    brute = std::max({brute, trilinear(acc, v + u, kVoxel), trilinear(acc, v + u * 0.5, kVoxel)});
  return brute;
}

/// Erode @a part as compensate does and compare every @a stride-th exact voxel's value with
/// the brute-force maximum over its E_v.
BruteStats compareWithBruteForce(const TriangleMesh& part, size_t stride) {
  const Erosion e = erodeAsCompensateDoes(part);
  const auto acc = e.part->getConstAccessor();
  BruteStats s;
  s.lowest = HUGE_VAL;
  s.highest = -HUGE_VAL;
  size_t n = 0;
  for (auto it = e.eroded->cbeginValueOn(); it; ++it) {
    if (n++ % stride) continue;
    const double brute = bruteForceMaximum(e, acc, it.getCoord());
    const double ours = double(*it) / kVoxel;
    s.missed += ours - brute < -0.05;
    s.deficit += std::max(0.0, brute - ours);
    s.lowest = std::min(s.lowest, ours - brute);
    s.highest = std::max(s.highest, ours - brute);
    ++s.voxels;
  }
  if (s.voxels) s.deficit /= double(s.voxels);
  return s;
}

// Without the fixed seeds (measured by disabling them) the plate misses by up to 4.9 voxels at
// 73% of its voxels. With the seeds but without the propagation of neighbours' optima, the
// refinement follows the best seed, which is not always in the global maximum's basin: the
// sphere missed by up to 0.51 voxel at 1.9% of its voxels, the plate by 0.79 at 2.6%. With
// both, the sphere's largest miss is 0.016 voxel and the plate's 0.35 voxel at 2 voxels; the
// bounds below hold that.
void report(const char* what, const BruteStats& s) {
  std::printf(
      "%s: %zu voxels, kernel - brute force in [%.4f, %.4f] voxel, %zu (%.1f%%) more "
      "than 0.05 voxel below, mean deficit %.4f voxel\n",
      what, s.voxels, s.lowest, s.highest, s.missed, 100.0 * double(s.missed) / double(s.voxels),
      s.deficit);
}

TEST(ErodeBruteForce, FacetedSphereAtTheCorner) {
  // 320 facets about 7 voxels across, 15 degrees apart: like the armadillo's mesh.
  const BruteStats s = compareWithBruteForce(makeSphere({14.3, 11.8, 0.1}, 0.05, 2), 5);
  report("icosphere", s);
  EXPECT_GT(s.voxels, 1000u);
  EXPECT_LE(s.highest, 0.05);  // the kernel's values are values of the field over E_v
  EXPECT_GE(s.lowest, -0.05);
  EXPECT_LE(double(s.missed), 0.002 * double(s.voxels));
  EXPECT_LE(s.deficit, 0.0005);
}

TEST(ErodeBruteForce, TiltedPlateThinnerThanTheCureDepth) {
  // 6 voxels thick (the cure depth is 7.5), tilted 25 degrees: the bullet reaches through it,
  // and at its high edge the maximum lies on the rim beyond the edge.
  const Vec3 centre{14.3, 11.8, 0.1};
  const TriangleMesh plate = rotatedAboutX(makeBox(centre, {0.1, 0.1, 0.012}, 20), centre, 25);
  const BruteStats s = compareWithBruteForce(plate, 2);
  report("plate", s);
  EXPECT_GT(s.voxels, 1000u);
  EXPECT_LE(s.highest, 0.05);
  EXPECT_GE(s.lowest, -0.5);
  EXPECT_LE(double(s.missed), 0.005 * double(s.voxels));
  EXPECT_LE(s.deficit, 0.001);
}

TEST(ErodeBruteForce, AGapThinnerThanTheCureDepthUnderAPlateKeepsTheVoxelsAboveItOut) {
  // Two plates 3 voxels apart: the bullet of a voxel just above the gap reaches through it
  // into the lower plate, so along its gradient (down, to the gap's ceiling) the field falls
  // to the lower plate's inside, below the voxel's own value; the maximum lies on the gap's
  // medial plane (+1.5 voxels) in another direction, and the voxel is outside the toolpath.
  // The maximiser used to stop at v itself there (on the old code: 392 of these 1,960 voxels
  // more than 0.05 voxel low, by up to 2.98 voxels, the toolpath reaching into the gap; on
  // thingi10k_908460 at 0.002 in, -3.2 voxels against +0.4), so every voxel is compared here,
  // settled ones included.
  const Vec3 centre{14.3, 11.8, 0.2};
  const double gapLow = 0.2 - 0.003, gapHigh = 0.2 + 0.003;  // inches: 3 voxels
  TriangleMesh part = makeBox({centre.x, centre.y, (0.1 + gapLow) / 2}, {0.2, 0.2, gapLow - 0.1});
  const TriangleMesh upper =
      makeBox({centre.x, centre.y, (gapHigh + 0.3) / 2}, {0.2, 0.2, 0.3 - gapHigh});
  checks::appendMesh(part, upper);
  const Erosion e = erodeAsCompensateDoes(part);
  const double hw = e.halfWidth;
  const auto acc = e.part->getConstAccessor();
  const auto out = e.eroded->getConstAccessor();
  // Columns over the middle of the plates (30 voxels in from their edges), from the gap's
  // ceiling up through the cure depth.
  const openvdb::Coord lo =
      e.part->transform().worldToIndexCellCentered({centre.x - 0.04, centre.y - 0.04, gapHigh});
  size_t voxels = 0, missed = 0, outside = 0;
  double worst = 0;
  for (int x = lo.x(); x < lo.x() + 40; x += 3)
    for (int y = lo.y(); y < lo.y() + 40; y += 3)
      for (int z = lo.z(); z < lo.z() + 10; ++z) {
        const openvdb::Coord c(x, y, z);
        // Clamped to the result's band.
        const double brute = std::clamp(bruteForceMaximum(e, acc, c), -hw, hw);
        const double ours = double(out.getValue(c)) / kVoxel;
        ++voxels;
        missed += ours < brute - 0.05;
        worst = std::min(worst, ours - brute);
        outside += brute > 0.1 && ours > 0;
      }
  std::printf(
      "above the gap: %zu voxels, %zu more than 0.05 voxel below the brute force "
      "(worst %.3f voxel); %zu outside the toolpath as they should be\n",
      voxels, missed, worst, outside);
  EXPECT_GT(voxels, 1000u);
  EXPECT_GT(outside, voxels / 4);  // the gap's reach is most of the 10 voxels above it
  EXPECT_EQ(missed, 0u);
  EXPECT_GE(worst, -0.05);
}

}  // namespace
