// The bounded mesher's local refinement (volume/kernel/split_beyond_bound): a coarse adaptive
// mesh of a sphere's level set, its triangles beyond the bound split in place, against the
// analytic sphere and the measure run afresh.
#include <gtest/gtest.h>
#include <openvdb/math/Proximity.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <set>
#include <tuple>

#include "helpers/mesh_checks.h"
#include "nuoffset/mesh/primitives.h"
#include "nuoffset/volume/extract.h"
#include "nuoffset/volume/kernel/mesh_crossings.h"
#include "nuoffset/volume/kernel/split_beyond_bound.h"
#include "nuoffset/volume/probe.h"
#include "nuoffset/volume/voxelize.h"

using namespace nuoffset;

namespace {

/// A sphere of 25 voxels meshed coarsely (adaptivity 0.05: merged regions whose chords sag
/// beyond 0.1 voxel), with its triangles' measured deviations and those beyond the bound.
struct CoarseSphere {
  const double dx = 0.01, radius = 0.25;
  const Vec3 c{0.013, -0.007, 0.004};
  const double bound = 0.1 * dx;
  openvdb::FloatGrid::Ptr grid;
  TriangleMesh mesh;
  std::vector<float> per;
  std::vector<uint32_t> beyond;
  MeshDeviation before;

  CoarseSphere() {
    grid = voxelizeMesh(makeSphere(c, radius, 7), dx, BandWidths{});
    ExtractOptions xo;
    xo.adaptivity = 0.05;
    mesh = extractSurface(*grid, xo);
    before = measureMeshDeviation(mesh, *grid, nullptr, &per);
    for (uint32_t t = 0; t < per.size(); ++t)
      if (per[t] > bound) beyond.push_back(t);
  }
  kernel::SplitContext context() const {
    kernel::SplitContext sc;
    sc.grid = grid.get();
    sc.maxDeviation = bound;
    return sc;
  }
};

/// A fresh measure of @a mesh gives @a per's figures (to 1e-6 voxel) for its triangles, and
/// @a beyond of them lie beyond @a bound. \return the fresh measure.
MeshDeviation expectMeasureInStep(const TriangleMesh& mesh, const CoarseSphere& sphere,
                                  const std::vector<float>& per, size_t beyond) {
  std::vector<float> fresh;
  const MeshDeviation after = measureMeshDeviation(mesh, *sphere.grid, nullptr, &fresh);
  EXPECT_LE(fresh.size(), per.size());
  size_t left = 0, changed = 0;
  for (size_t t = 0; t < fresh.size() && t < per.size(); ++t) {
    left += fresh[t] > sphere.bound;
    changed += std::fabs(fresh[t] - per[t]) > 1e-6f * float(sphere.dx);
  }
  EXPECT_EQ(changed, 0u);
  EXPECT_EQ(left, beyond);
  return after;
}

}  // namespace

TEST(SplitBeyondBound, ASphereMeshedCoarselyComesWithinTheBoundClosedAndOutward) {
  CoarseSphere sphere;
  const double dx = sphere.dx, radius = sphere.radius, bound = sphere.bound;
  const Vec3 c = sphere.c;
  openvdb::FloatGrid::Ptr grid = sphere.grid;
  TriangleMesh& mesh = sphere.mesh;
  std::vector<float>& per = sphere.per;
  const std::vector<uint32_t>& beyond = sphere.beyond;
  const MeshDeviation before = sphere.before;
  ASSERT_GT(beyond.size(), 10u) << "the coarse mesh should have triangles beyond the bound";
  const size_t vertices = mesh.vertices.size(), triangles = mesh.triangles.size();
  const double volume = mesh.signedVolume();

  const kernel::SplitContext sc = sphere.context();
  const kernel::SplitStats st = kernel::splitBeyondBound(mesh, per, beyond, sc);
  std::printf(
      "sphere of 25 voxels at adaptivity 0.05: %zu triangles, %zu beyond %.1f voxel (max %.3f "
      "voxel); %d rounds split %zu edges: %zu triangles, %zu left beyond\n",
      triangles, beyond.size(), bound / dx, before.max / dx, st.rounds, st.edges,
      mesh.triangles.size(), st.beyond);

  // Closed, manifold, outward, one shell, and nearer the sphere's volume (the chords sag
  // inward; measured: 1.05% short before, 0.47% after).
  EXPECT_EQ(checks::watertightOutward(mesh), "");
  const double exact = 4.0 / 3.0 * M_PI * radius * radius * radius;
  std::printf("  volume %.4f%% of the sphere's before, %.4f%% after\n", 100 * volume / exact,
              100 * mesh.signedVolume() / exact);
  EXPECT_LT(std::fabs(mesh.signedVolume() - exact), std::fabs(volume - exact));
  EXPECT_EQ(mesh.vertices.size(), vertices + st.edges);
  EXPECT_GT(mesh.triangles.size(), triangles);
  // The triangles' deviations are kept in step: a fresh measure gives the same figures, and
  // what is left beyond is what the split reports.
  ASSERT_EQ(mesh.triangles.size(), per.size());
  const MeshDeviation after = expectMeasureInStep(mesh, sphere, per, st.beyond);
  EXPECT_LT(after.max, before.max);
  EXPECT_EQ(st.beyond, 0u) << "a sphere of 25 voxels comes within 0.1 voxel (one round)";
  // Every new vertex lies on the sphere: the trilinear zero crossing of its level set, within
  // the voxelization's and the interpolation's hundredths of a voxel (measured 0.0103).
  double worst = 0;
  for (size_t v = vertices; v < mesh.vertices.size(); ++v)
    worst = std::max(worst, std::fabs(length(mesh.vertices[v] - c) - radius) / dx);
  std::printf("  new vertices: within %.4f voxel of the sphere\n", worst);
  EXPECT_LT(worst, 0.05);
}

TEST(SplitBeyondBound, NothingBeyondChangesNothing) {
  const double dx = 0.01;
  openvdb::FloatGrid::Ptr grid = voxelizeMesh(makeSphere({0, 0, 0}, 0.2, 6), dx, BandWidths{});
  TriangleMesh mesh = extractSurface(*grid);
  const TriangleMesh copy = mesh;
  std::vector<float> per;
  measureMeshDeviation(mesh, *grid, nullptr, &per);
  kernel::SplitContext sc;
  sc.grid = grid.get();
  sc.maxDeviation = 0.1 * dx;
  const kernel::SplitStats st = kernel::splitBeyondBound(mesh, per, {}, sc);
  EXPECT_EQ(st.edges, 0u);
  EXPECT_EQ(st.rounds, 0);
  EXPECT_EQ(mesh.triangles, copy.triangles);
  EXPECT_EQ(mesh.vertices.size(), copy.vertices.size());
}

TEST(SplitBeyondBound, NoTriangleWithACornerOutsideItsBoxChanges) {
  // A tile's own columns: the neighbouring tile writes the triangles with a corner outside,
  // so they must stay as they are, and every piece must stay inside; the rest of the sphere
  // is split as without the box.
  CoarseSphere sphere;
  const double bound = sphere.bound;
  const Vec3 c = sphere.c;
  openvdb::FloatGrid::Ptr grid = sphere.grid;
  TriangleMesh& mesh = sphere.mesh;
  std::vector<float>& per = sphere.per;
  const std::vector<uint32_t>& beyond = sphere.beyond;
  Box3 within;  // x below the sphere's centre, unbounded in y and z
  within.min = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
  within.max = {c.x, HUGE_VAL, HUGE_VAL};
  auto outside = [&](const TriangleMesh& m, const std::array<uint32_t, 3>& t) {
    return !within.containsHalfOpen(m.vertices[t[0]]) ||
           !within.containsHalfOpen(m.vertices[t[1]]) || !within.containsHalfOpen(m.vertices[t[2]]);
  };
  std::set<std::array<uint32_t, 3>> kept;  // the triangles with a corner outside
  size_t keptBeyond = 0;
  for (uint32_t t = 0; t < mesh.triangles.size(); ++t)
    if (outside(mesh, mesh.triangles[t]))
      kept.insert(mesh.triangles[t]), keptBeyond += per[t] > bound;
  ASSERT_GT(keptBeyond, 0u) << "the other half should hold triangles beyond the bound";
  const size_t vertices = mesh.vertices.size();
  kernel::SplitContext sc = sphere.context();
  sc.within = within;
  const kernel::SplitStats st = kernel::splitBeyondBound(mesh, per, beyond, sc);
  std::printf("half a sphere: %zu of %zu beyond have a corner outside; %zu edges split, %zu left\n",
              keptBeyond, beyond.size(), st.edges, st.beyond);
  EXPECT_GT(st.edges, 0u);
  EXPECT_EQ(checks::watertightOutward(mesh), "");
  // Every triangle with a corner outside is still there, as it was; every new vertex is in.
  size_t found = 0;
  for (const auto& t : mesh.triangles) found += kept.count(t);
  EXPECT_EQ(found, kept.size());
  size_t newOutside = 0;
  for (size_t v = vertices; v < mesh.vertices.size(); ++v)
    newOutside += !within.containsHalfOpen(mesh.vertices[v]);
  EXPECT_EQ(newOutside, 0u);
  // What is left beyond has a corner outside, or an edge of a triangle that has one.
  std::set<std::pair<uint32_t, uint32_t>> blocked;  // undirected
  for (const auto& t : mesh.triangles)
    if (outside(mesh, t))
      for (int k = 0; k < 3; ++k) blocked.insert(std::minmax(t[size_t(k)], t[size_t((k + 1) % 3)]));
  std::vector<float> fresh;
  measureMeshDeviation(mesh, *grid, nullptr, &fresh);
  size_t left = 0, leftFree = 0;
  for (size_t t = 0; t < fresh.size(); ++t) {
    if (!(fresh[t] > bound)) continue;
    ++left;
    const auto& tri = mesh.triangles[t];
    bool touches = outside(mesh, tri);
    for (int k = 0; k < 3; ++k)
      touches |= blocked.count(std::minmax(tri[size_t(k)], tri[size_t((k + 1) % 3)])) > 0;
    leftFree += !touches;
  }
  EXPECT_GT(left, 0u);
  EXPECT_EQ(left, st.beyond);
  EXPECT_EQ(leftFree, 0u);
}

namespace {

/// The coarse sphere split beside a small tetrahedron centred on the midpoint that the split
/// moves farthest from the sphere's mesh, its corners @a reach of that distance away (so
/// that every piece at that midpoint runs into it). Checked for crossings as written, the
/// midpoints whose pieces cross it move back toward their edges' middles, halfway first;
/// every other midpoint stays where the split with no check put it. \return the midpoints
/// left halfway back; @a farthestHalfway: whether that midpoint is one of them.
size_t splitBesideATetrahedron(double reach, bool& farthestHalfway) {
  CoarseSphere coarse;
  const double dx = coarse.dx;
  openvdb::FloatGrid::Ptr grid = coarse.grid;
  const TriangleMesh& sphere = coarse.mesh;
  std::vector<float> per = coarse.per;
  const std::vector<uint32_t>& beyond = coarse.beyond;
  kernel::SplitContext sc = coarse.context();
  // The split with no check, on the sphere alone.
  TriangleMesh plain = sphere;
  EXPECT_GT(beyond.size(), 10u);
  kernel::splitBeyondBound(plain, per, beyond, sc);
  const size_t first = sphere.vertices.size(), added = plain.vertices.size() - first;
  if (added == 0) {
    ADD_FAILURE() << "the split added no midpoint";
    return 0;
  }
  // Distance (world) from p to the unsplit mesh: 0 on it.
  auto toSphereMesh = [&](const Vec3& p) {
    double best = HUGE_VAL;
    for (const auto& t : sphere.triangles) {
      const openvdb::Vec3d a(sphere.vertices[t[0]].x, sphere.vertices[t[0]].y,
                             sphere.vertices[t[0]].z);
      const openvdb::Vec3d b(sphere.vertices[t[1]].x, sphere.vertices[t[1]].y,
                             sphere.vertices[t[1]].z);
      const openvdb::Vec3d e(sphere.vertices[t[2]].x, sphere.vertices[t[2]].y,
                             sphere.vertices[t[2]].z);
      openvdb::Vec3d uvw;
      const openvdb::Vec3d q(p.x, p.y, p.z);
      best = std::min(best,
                      (q - openvdb::math::closestPointOnTriangleToPoint(a, e, b, q, uvw)).length());
    }
    return best;
  };
  size_t far = 0;
  double farthest = 0;
  for (size_t i = 0; i < added; ++i) {
    const double d = toSphereMesh(plain.vertices[first + i]);
    if (d > farthest) farthest = d, far = i;
  }
  EXPECT_GT(farthest, 0.05 * dx);
  // The tetrahedron: centred on that midpoint, its corners @a reach of that distance away.
  TriangleMesh mesh = sphere;
  const Vec3 m = plain.vertices[first + far];
  const double s = reach * farthest / std::sqrt(3.0);
  const uint32_t o = uint32_t(mesh.vertices.size());
  for (const Vec3& d : {Vec3{1, 1, 1}, Vec3{1, -1, -1}, Vec3{-1, 1, -1}, Vec3{-1, -1, 1}})
    mesh.vertices.push_back(m + d * s);
  const std::vector<std::array<uint32_t, 3>> tetra{
      {o, o + 1, o + 2}, {o, o + 3, o + 1}, {o, o + 2, o + 3}, {o + 1, o + 3, o + 2}};
  mesh.triangles.insert(mesh.triangles.end(), tetra.begin(), tetra.end());
  {
    TriangleMesh alone;
    alone.vertices.assign(mesh.vertices.begin() + o, mesh.vertices.end());
    for (const auto& t : tetra) alone.triangles.push_back({t[0] - o, t[1] - o, t[2] - o});
    EXPECT_GT(alone.signedVolume(), 0) << "the tetrahedron is outward";
  }
  EXPECT_TRUE(kernel::crossingTriangles(mesh, 1.0).empty()) << "nothing crosses before the split";
  measureMeshDeviation(mesh, *grid, nullptr, &per);
  {  // Without the check, the split crosses the tetrahedron.
    TriangleMesh unchecked = mesh;
    std::vector<float> p = per;
    kernel::splitBeyondBound(unchecked, p, beyond, sc);
    EXPECT_FALSE(kernel::crossingTriangles(unchecked, 1.0).empty());
  }
  sc.writtenScale = 1.0;
  const kernel::SplitStats st = kernel::splitBeyondBound(mesh, per, beyond, sc);
  std::printf(
      "sphere and a tetrahedron reaching %.2f of the way to the midpoint %.3f voxel off the "
      "mesh: %zu edges split, %zu midpoints moved back (%zu halfway), %zu pieces crossing, %zu "
      "left beyond\n",
      reach, farthest / dx, st.edges, st.unfolded, st.halfway, st.crossingPieces, st.beyond);
  EXPECT_EQ(st.edges, added);
  EXPECT_EQ(st.crossingPieces, 0u);
  EXPECT_TRUE(kernel::crossingTriangles(mesh, 1.0).empty());
  EXPECT_GE(st.unfolded, 1u);
  EXPECT_LE(st.unfolded, 12u) << "only the midpoints around the tetrahedron";
  // A midpoint moved all the way back lies on the unsplit mesh (its edge's middle); one moved
  // halfway, midway between where the unchecked split put it and such a point. The others
  // are where the split without the check put them. The sphere stays closed and outward, and
  // the tetrahedron as it was (its triangles last: triangles keep their order).
  size_t middle = 0, halfway = 0, same = 0;
  farthestHalfway = false;
  for (size_t i = 0; i < added; ++i) {
    const Vec3& v = mesh.vertices[o + 4 + i];
    const Vec3& placed = plain.vertices[first + i];
    if (v.x == placed.x && v.y == placed.y && v.z == placed.z) {
      ++same;
    } else if (toSphereMesh(v) < 1e-12) {
      ++middle;
    } else {
      ++halfway;
      EXPECT_LT(toSphereMesh(v * 2.0 - placed), 1e-12) << "midpoint " << i;
      farthestHalfway |= i == far;
    }
  }
  EXPECT_EQ(middle + halfway, st.unfolded);
  EXPECT_EQ(halfway, st.halfway);
  EXPECT_EQ(same + middle + halfway, added);
  EXPECT_GT(length(mesh.vertices[o + 4 + far] - plain.vertices[first + far]), 0.0)
      << "the farthest midpoint moved";
  const std::vector<std::array<uint32_t, 3>> last(mesh.triangles.end() - 4, mesh.triangles.end());
  EXPECT_EQ(last, tetra);
  TriangleMesh split = mesh;
  split.triangles.resize(split.triangles.size() - 4);
  EXPECT_EQ(checks::watertightOutward(split), "");
  // The measure is kept in step (the sphere's triangles come first), and what is left
  // beyond is what the split reports.
  EXPECT_EQ(mesh.triangles.size(), per.size());
  expectMeasureInStep(split, coarse, per, st.beyond);
  return halfway;
}

}  // namespace

TEST(SplitBeyondBound, AMidpointWhosePiecesCrossMovesHalfwayBackAndThenToItsEdgesMiddle) {
  // A tetrahedron reaching 0.8 of the way: halfway back, the pieces still run into it, and
  // the midpoint goes on to its edge's middle, in the plane of the triangles it splits.
  bool farthestHalfway = true;
  EXPECT_EQ(splitBesideATetrahedron(0.8, farthestHalfway), 0u);
  EXPECT_FALSE(farthestHalfway);
  // Reaching 0.4 of the way: halfway back clears it, and half the sag is kept.
  EXPECT_GE(splitBesideATetrahedron(0.4, farthestHalfway), 1u);
  EXPECT_TRUE(farthestHalfway);
}

namespace {

/// The triangles of @a mesh whose centroids lie in @a box (as ExtractOptions::countedIn
/// judges), each as its corners' coordinates, rotated to start at the least: comparable
/// across meshes whatever their vertex and triangle order.
std::vector<std::array<Vec3, 3>> trianglesCountedIn(const TriangleMesh& mesh, const Box3& box) {
  auto less = [](const Vec3& a, const Vec3& b) {
    return std::tie(a.x, a.y, a.z) < std::tie(b.x, b.y, b.z);
  };
  std::vector<std::array<Vec3, 3>> out;
  for (const auto& t : mesh.triangles) {
    const Vec3 centroid = (mesh.vertices[t[0]] + mesh.vertices[t[1]] + mesh.vertices[t[2]]) / 3.0;
    if (!box.containsHalfOpen(centroid)) continue;
    std::array<Vec3, 3> p{mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]]};
    const int first = int(std::min_element(p.begin(), p.end(), less) - p.begin());
    std::rotate(p.begin(), p.begin() + first, p.end());
    out.push_back(p);
  }
  std::sort(out.begin(), out.end(), [&](const auto& a, const auto& b) {
    return std::lexicographical_compare(a.begin(), a.end(), b.begin(), b.end(), less);
  });
  return out;
}

}  // namespace

TEST(SplitBeyondBound, OnlyTheTrianglesCountedSteerTheRefinement) {
  // A tile writes only the triangles in its own columns (countedIn). The rest of its grid
  // (its neighbours' triangles, and the wall where its ring's faces cut the interior) must
  // not change them: here small spheres outside the columns, so coarse that with them more
  // than kMaxSplitShare of all the triangles lie beyond the bound. The large sphere's
  // triangles are what its grid alone gives, bit for bit.
  const double dx = 0.01, radius = 0.25;
  const Vec3 c{0.013, -0.007, 0.004};
  const TriangleMesh large = makeSphere(c, radius, 7);
  TriangleMesh both = large;  // and 12 spheres of 4 voxels' radius, beyond its columns
  for (int k = 0; k < 12; ++k) {
    const TriangleMesh small =
        makeSphere(c + Vec3{radius + 0.3 + 0.1 * (k % 2), 0.1 * (k / 2) - 0.25, 0}, 0.04, 3);
    checks::appendMesh(both, small);
  }
  openvdb::FloatGrid::Ptr alone = voxelizeMesh(large, dx, BandWidths{});
  openvdb::FloatGrid::Ptr withJunk = voxelizeMesh(both, dx, BandWidths{});
  // The columns hold the large sphere and end 13 voxels short of the small spheres' band: no
  // leaf that holds a vertex of a counted triangle holds one of their cells.
  Box3 counted;
  counted.min = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
  counted.max = {c.x + radius + 0.1, HUGE_VAL, HUGE_VAL};
  ExtractOptions xo;
  xo.adaptivity = 0.015;
  xo.maxDeviation = 0.1 * dx;
  // Beyond the bound as meshed without it: more than kMaxSplitShare of all the triangles.
  std::vector<float> per;
  ExtractOptions plain;
  plain.adaptivity = xo.adaptivity;
  const TriangleMesh unbounded = extractSurface(*withJunk, plain);
  measureMeshDeviation(unbounded, *withJunk, nullptr, &per);
  size_t junkBeyond = 0, largeBeyond = 0;
  for (size_t t = 0; t < unbounded.triangles.size(); ++t) {
    const auto& tri = unbounded.triangles[t];
    const Vec3 centroid =
        (unbounded.vertices[tri[0]] + unbounded.vertices[tri[1]] + unbounded.vertices[tri[2]]) /
        3.0;
    const bool beyond = per[t] > 0.1 * dx;
    (counted.containsHalfOpen(centroid) ? largeBeyond : junkBeyond) += beyond;
  }
  ExtractStats fromAlone, fromBoth;
  const TriangleMesh a = extractSurface(*alone, xo, &fromAlone);
  xo.countedIn = counted;
  const TriangleMesh b = extractSurface(*withJunk, xo, &fromBoth);
  const auto ta = trianglesCountedIn(a, counted), tb = trianglesCountedIn(b, counted);
  std::printf(
      "sphere of 25 voxels: %zu triangles alone (%d meshings, %zu edges split), %zu beside 12 "
      "small ones (%d); unbounded, %zu of its and %zu of theirs beyond the bound, of %zu\n",
      ta.size(), fromAlone.meshings, fromAlone.splitEdges, tb.size(), fromBoth.meshings,
      largeBeyond, junkBeyond, unbounded.triangles.size());
  ASSERT_GT(largeBeyond + junkBeyond, kMaxSplitShare * double(unbounded.triangles.size()))
      << "the small spheres should take the share beyond the bound past the split's";
  ASSERT_GT(fromAlone.splitEdges, 0u) << "the large sphere should need the split";
  EXPECT_EQ(fromBoth.meshings, fromAlone.meshings);
  ASSERT_EQ(tb.size(), ta.size());
  size_t differ = 0;
  for (size_t t = 0; t < ta.size(); ++t)
    for (int k = 0; k < 3; ++k)
      differ += !(ta[t][k].x == tb[t][k].x && ta[t][k].y == tb[t][k].y && ta[t][k].z == tb[t][k].z);
  EXPECT_EQ(differ, 0u);
  EXPECT_LE(measureMeshDeviation(a, *alone).max, xo.maxDeviation);
}
