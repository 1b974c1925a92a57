// The erosion's maximum of phi_F over v + E_v against brute force, on faceted parts at the
// platform corner: phi_F has kinks everywhere (facet creases, edges, the medial axis of a
// plate thinner than the cure depth), so the field over E_v has several local maxima and the
// kernel's seeds and its propagation of neighbours' optima decide whether it finds the global
// one. Only voxels the kernel computed exactly are compared, not the ones it settled.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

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

/// Erode @a part as compensate does and compare every @a stride-th exact voxel's value with
/// the largest field value over dense samples of its E_v (boundary and a half-size copy).
BruteStats compareWithBruteForce(const TriangleMesh& part, size_t stride) {
  initializeOpenVdb();
  const MachineProfile machine = loadMachineProfile("viper-pro-like");
  auto shape = makeCureShape(machine, false);
  const double hw = erosionHalfWidth(CompensateOptions{}.halfWidth);
  const BandWidths band = partBandFor(*shape, part, kVoxel, hw);
  const openvdb::FloatGrid::Ptr grid = voxelizeMesh(part, kVoxel, band);
  MorphologyOptions eo;
  eo.halfWidth = hw;
  eo.interiorBand = band.interior;
  const openvdb::FloatGrid::Ptr eroded = erodeByCureShape(*grid, *shape, eo);
  const auto acc = grid->getConstAccessor();
  BruteStats s;
  s.lowest = HUGE_VAL;
  s.highest = -HUGE_VAL;
  size_t n = 0;
  for (auto it = eroded->cbeginValueOn(); it; ++it) {
    if (n++ % stride) continue;
    const openvdb::Coord c = it.getCoord();
    const openvdb::Vec3d w = grid->transform().indexToWorld(c);
    const LocalShape E = shape->at({w.x(), w.y(), w.z()}).scaled(1 / kVoxel);
    const std::vector<Vec3> boundary = E.boundarySamples(32, 128);
    const Vec3 v(c.x(), c.y(), c.z());
    double brute = -HUGE_VAL;
    for (const Vec3& u : boundary)
      brute = std::max({brute, trilinear(acc, v + u, kVoxel), trilinear(acc, v + u * 0.5, kVoxel)});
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

}  // namespace
