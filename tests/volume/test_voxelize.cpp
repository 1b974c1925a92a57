// voxelizeMesh against OpenVDB's own meshToVolume: it runs meshToVolume without its
// renormalization and trimming and does those two steps itself (faster), so every active
// voxel, every value and every tile must be the same, bit for bit.
#include <gtest/gtest.h>

#include <openvdb/math/Proximity.h>

#include <cmath>
#include <limits>

#include <cstdio>
#include <string>

#include "helpers/mesh_checks.h"
#include "nuoffset/machine/machine_profile.h"
#include "nuoffset/machine/place_on_platform.h"
#include "nuoffset/mesh/primitives.h"
#include "nuoffset/mesh/read_mesh.h"
#include "nuoffset/volume/voxelize.h"
#include "nuoffset/volume/voxelize_region.h"

using namespace nuoffset;

namespace {

/// Compare voxelizeMesh with meshToVolume (all default steps); "" when identical.
std::string compareWithMeshToVolume(const TriangleMesh& mesh, double dx, const BandWidths& band) {
  const openvdb::FloatGrid::Ptr ref = voxelizeMeshWithOpenVdb(mesh, dx, band);
  const openvdb::FloatGrid::Ptr ours = voxelizeMesh(mesh, dx, band);
  if (ref->activeVoxelCount() != ours->activeVoxelCount())
    return "active voxels " + std::to_string(ours->activeVoxelCount()) + " against " +
           std::to_string(ref->activeVoxelCount());
  if (ref->background() != ours->background()) return "backgrounds differ";
  auto acc = ours->getConstAccessor();
  size_t differ = 0;
  for (auto it = ref->cbeginValueAll(); it; ++it) {
    const openvdb::Coord c = it.getCoord();
    if (acc.isValueOn(c) != it.isValueOn() || acc.getValue(c) != *it) ++differ;
  }
  std::printf("%zu active voxels, %zu values or states differ\n", size_t(ref->activeVoxelCount()),
              differ);
  return differ ? std::to_string(differ) + " voxels or tiles differ" : "";
}

}  // namespace

TEST(VoxelizeMesh, EqualsMeshToVolumeForABoxWithATrimmedBand) {
  // An exterior band under 4 voxels: meshToVolume trims the band after renormalizing.
  EXPECT_EQ(
      compareWithMeshToVolume(makeBox({14.3, 11.8, 0.4}, {0.6, 0.5, 0.4}, 17), 0.004, {3, 10}), "");
}

TEST(VoxelizeMesh, EqualsMeshToVolumeForAFrameAndASphere) {
  EXPECT_EQ(compareWithMeshToVolume(makeFrame({2, -3, 0.3}, {0.8, 0.6, 0.3}, 0.3), 0.004, {4, 12}),
            "");
  EXPECT_EQ(compareWithMeshToVolume(makeSphere({-5, 4, 0.5}, 0.4, 4), 0.004, {3, 9}), "");
}

TEST(VoxelizeMesh, EqualsMeshToVolumeForTheArmadillo) {
  // Organic: here renormalization mends distances the band expansion took from a wrong
  // triangle (up to 1.3 voxels), so the step is really exercised.
  const std::string models = checks::sharedModels();
  if (models.empty()) GTEST_SKIP() << "../shared/models is absent; the armadillo is not tested";
  TriangleMesh m = readMesh(models + "/parts/armadillo_100k.stl");
  const Box3 b = m.bounds();
  m.scale(1.5 / (b.max.z - b.min.z));
  const MachineProfile machine = loadMachineProfile("viper-pro-like");
  Placement pl;
  pl.at = std::array<double, 2>{10, 8};
  m = placeOnPlatform(std::move(m), machine.unit, pl, machine, "armadillo");
  EXPECT_EQ(compareWithMeshToVolume(m, 0.006, {3, 10}), "");
}

namespace {

/// The exact signed distance (voxels) from index-space point @a p to @a mesh (world units,
/// voxel @a dx), by brute force over every triangle; the sign by the winding number.
double bruteForceDistance(const TriangleMesh& mesh, double dx, const openvdb::Vec3d& p) {
  double best = std::numeric_limits<double>::max(), winding = 0;
  for (const auto& t : mesh.triangles) {
    openvdb::Vec3d v[3], uvw;
    for (int k = 0; k < 3; ++k) {
      const Vec3& q = mesh.vertices[t[k]];
      v[k] = openvdb::Vec3d(q.x / dx, q.y / dx, q.z / dx);
    }
    best = std::min(
        best,
        (openvdb::math::closestPointOnTriangleToPoint(v[0], v[1], v[2], p, uvw) - p).lengthSqr());
    // Van Oosterom and Strackee's solid angle of the triangle seen from p.
    const openvdb::Vec3d a = v[0] - p, b = v[1] - p, c = v[2] - p;
    const double la = a.length(), lb = b.length(), lc = c.length();
    winding += 2 * std::atan2(a.dot(b.cross(c)),
                              la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb);
  }
  const bool inside = std::fabs(winding) > 2 * M_PI;
  return inside ? -std::sqrt(best) : std::sqrt(best);
}

/// voxelizeRegion over a mesh's whole level set against brute-force distances and winding
/// numbers (independent truth), at every voxel either voxelizeRegion or meshToVolume (through
/// voxelizeMesh) holds active: their values (voxels) within @a tol, their signs, and whether
/// the band holds exactly the voxels nearer than its widths. "" when voxelizeRegion agrees
/// everywhere; meshToVolume's own figures are printed beside it.
std::string compareRegionWithTruth(const TriangleMesh& mesh, double dx, const BandWidths& band,
                                   double tol) {
  const openvdb::FloatGrid::Ptr ours = voxelizeRegion(mesh, dx, band, levelSetBox(mesh, dx, band));
  const openvdb::FloatGrid::Ptr ref = voxelizeMesh(mesh, dx, band);
  openvdb::BoolGrid both(false);
  both.tree().topologyUnion(ours->tree());
  both.tree().topologyUnion(ref->tree());
  auto a = ours->getConstAccessor();
  auto r = ref->getConstAccessor();
  size_t voxels = 0, values = 0, signs = 0, states = 0, refValues = 0, refSigns = 0;
  double worst = 0, refWorst = 0;
  for (auto it = both.cbeginValueOn(); it; ++it, ++voxels) {
    const openvdb::Coord c = it.getCoord();
    const double truth = bruteForceDistance(mesh, dx, openvdb::Vec3d(c.x(), c.y(), c.z()));
    const double inBand = truth >= 0 ? band.exterior : band.interior;
    const bool expectOn = std::fabs(truth) < inBand - 1e-4;
    const double v = a.getValue(c) / dx, w = r.getValue(c) / dx;
    if (std::fabs(truth) > 1e-4) {
      signs += (v < 0) != (truth < 0);
      refSigns += (w < 0) != (truth < 0);
    }
    if (expectOn) {
      states += !a.isValueOn(c);
      worst = std::max(worst, std::fabs(v - truth));
      values += std::fabs(v - truth) > tol;
      refWorst = std::max(refWorst, std::fabs(w - truth));
      refValues += std::fabs(w - truth) > tol;
    } else if (std::fabs(truth) > inBand + 1e-4) {
      states += a.isValueOn(c);
    }
  }
  std::printf(
      "%zu voxels: voxelizeRegion %zu values beyond %g voxel (largest %.2g), %zu signs, "
      "%zu band states wrong; meshToVolume %zu values (largest %.2g), %zu signs wrong\n",
      voxels, values, tol, worst, signs, states, refValues, refWorst, refSigns);
  if (values || signs || states)
    return std::to_string(values) + " values, " + std::to_string(signs) + " signs, " +
           std::to_string(states) + " states wrong";
  return "";
}

/// A region of @a mesh's level set cut at @a cut (voxel indices) against the whole box:
/// every voxel of the region bit for bit. "" when identical.
std::string compareCutRegion(const TriangleMesh& mesh, double dx, const BandWidths& band,
                             const openvdb::CoordBBox& cut) {
  const openvdb::CoordBBox box = levelSetBox(mesh, dx, band);
  const openvdb::FloatGrid::Ptr whole = voxelizeRegion(mesh, dx, band, box);
  const openvdb::FloatGrid::Ptr tile = voxelizeRegion(mesh, dx, band, cut);
  auto a = whole->getConstAccessor();
  auto b = tile->getConstAccessor();
  size_t differ = 0, checked = 0;
  for (openvdb::Coord c = cut.min(); c.x() <= cut.max().x(); ++c.x())
    for (c.y() = cut.min().y(); c.y() <= cut.max().y(); ++c.y())
      for (c.z() = cut.min().z(); c.z() <= cut.max().z(); ++c.z()) {
        ++checked;
        if (a.isValueOn(c) != b.isValueOn(c) || a.getValue(c) != b.getValue(c)) ++differ;
      }
  // Outside the region the tile holds nothing.
  const openvdb::CoordBBox active = tile->evalActiveVoxelBoundingBox();
  if (!tile->empty() && !cut.isInside(active)) return "active voxels outside the region";
  std::printf("%zu voxels of the cut region checked, %zu differ\n", checked, differ);
  return differ ? std::to_string(differ) + " voxels differ" : "";
}

}  // namespace

TEST(VoxelizeRegion, ExactDistancesAndSignsOnABoxAFrameAndASphere) {
  // Within float rounding of the exact distance (1e-5 voxel), where meshToVolume is off by
  // up to 0.15 voxel (sphere), 0.12 (rotated box) and a whole voxel with 76 wrong signs
  // (its renormalization at the frame's reflex edges).
  EXPECT_EQ(compareRegionWithTruth(makeBox({14.3, 11.8, 0.4}, {0.15, 0.12, 0.1}, 17), 0.004, {3, 9},
                                   1e-5),
            "");
  EXPECT_EQ(
      compareRegionWithTruth(makeFrame({2, -3, 0.3}, {0.2, 0.15, 0.08}, 0.07), 0.004, {3, 9}, 1e-5),
      "");
  EXPECT_EQ(compareRegionWithTruth(makeSphere({-5, 4, 0.5}, 0.1, 3), 0.004, {3, 9}, 1e-5), "");
}

TEST(VoxelizeRegion, ACutRegionEqualsTheWholeBitForBit) {
  // A frame (a hole through it) cut through its wall, its hole and a corner: the cut
  // surface is open, yet signs and values equal the whole part's.
  const TriangleMesh frame = makeFrame({2, -3, 0.3}, {0.4, 0.3, 0.15}, 0.15);
  const double dx = 0.004;
  const openvdb::CoordBBox box = levelSetBox(frame, dx, {3, 12});
  const openvdb::Coord mid = openvdb::Coord::round(box.getCenter());
  EXPECT_EQ(compareCutRegion(frame, dx, {3, 12},
                             openvdb::CoordBBox(box.min(), openvdb::Coord(mid.x() + 3, mid.y() - 5,
                                                                          box.max().z()))),
            "");
  EXPECT_EQ(compareCutRegion(
                frame, dx, {3, 12},
                openvdb::CoordBBox(openvdb::Coord(mid.x() - 40, mid.y() - 8, box.min().z()),
                                   openvdb::Coord(mid.x() + 7, box.max().y(), box.max().z()))),
            "");
  // A sphere with a region through its middle (columns that cross it twice).
  const TriangleMesh sphere = makeSphere({-5, 4, 0.5}, 0.3, 4);
  const openvdb::CoordBBox sb = levelSetBox(sphere, dx, {3, 9});
  const openvdb::Coord sc = openvdb::Coord::round(sb.getCenter());
  EXPECT_EQ(
      compareCutRegion(sphere, dx, {3, 9},
                       openvdb::CoordBBox(sc.offsetBy(-20, -16, -200), sc.offsetBy(16, 24, 200))),
      "");
}
