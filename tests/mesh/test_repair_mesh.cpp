// Repairs of a mesher's defects (mesh/repair_mesh.h) and the STL writer that writes only valid
// meshes, checked against an independent reading of the written file
// (checks::stlSlicerDefects: own parser, float welding, edge and fan counts).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "helpers/defect_fixtures.h"
#include "helpers/mesh_checks.h"
#include "nuoffset/mesh/primitives.h"
#include "nuoffset/mesh/repair_mesh.h"
#include "nuoffset/mesh/write_stl.h"

namespace {

using namespace nuoffset;
namespace fs = std::filesystem;

/// Two meshes as one, vertices with equal coordinates welded (as an STL reader would).
TriangleMesh joined(const TriangleMesh& a, const TriangleMesh& b) {
  TriangleMesh m = a;
  checks::appendMesh(m, b);
  weldExactDuplicates(m);
  return m;
}

double largestMove(const TriangleMesh& before, const TriangleMesh& after) {
  // Every vertex after the repair lies near some vertex before it (brute force: small meshes).
  double worst = 0;
  for (const Vec3& p : after.vertices) {
    double best = HUGE_VAL;
    for (const Vec3& q : before.vertices) best = std::min(best, length(p - q));
    worst = std::max(worst, best);
  }
  return worst;
}

/// Repair @a m (sheet separation 1e-3), which has one zero-area triangle and no topological
/// defect (its fin or sliver may cross its neighbour), into a mesh with no defect.
MeshRepair repairOneZeroAreaTriangle(TriangleMesh& m) {
  const MeshDefects d = findDefects(m, /*countSelfIntersections=*/false);
  EXPECT_EQ(d.zeroAreaTriangles, 1u) << d.describe();
  EXPECT_FALSE(d.topological()) << d.describe();
  const MeshRepair r = repairMesh(m, 1e-3);
  EXPECT_FALSE(r.after.any()) << r.after.describe();
  return r;
}

TEST(RepairMesh, TwoBoxesTouchingAlongAnEdgeArePartedIntoTwoValidSheets) {
  const TriangleMesh m0 =
      joined(makeBox({0.5, 0.5, 0.5}, {1, 1, 1}), makeBox({1.5, 1.5, 0.5}, {1, 1, 1}));
  const MeshDefects d = findDefects(m0);
  EXPECT_EQ(d.nonManifoldEdges, 1u);
  EXPECT_EQ(d.nonManifoldVertices, 2u);
  EXPECT_EQ(d.boundaryEdges, 0u);
  TriangleMesh m = m0;
  const MeshRepair r = repairMesh(m, 1e-3);
  EXPECT_FALSE(r.after.any()) << r.after.describe();
  EXPECT_EQ(r.splitVertices, 2u);
  EXPECT_LE(largestMove(m0, m), 1e-3 + 1e-12);
  EXPECT_NEAR(m.signedVolume(), 2.0, 2e-3);
  const std::string d2 = checks::scratchDir("repair_edge");
  const MeshRepair w = writeValidStl(m0, d2 + "/two.stl", 1.0, "two boxes", 1e-3);
  EXPECT_TRUE(w.before.any());
  EXPECT_FALSE(w.after.any());
  size_t n = 0;
  EXPECT_EQ(checks::stlSlicerDefects(d2 + "/two.stl", &n), "");
  EXPECT_EQ(n, 24u);
}

TEST(RepairMesh, TwoBoxesTouchingAtACornerGetACornerEach) {
  const TriangleMesh m0 =
      joined(makeBox({0.5, 0.5, 0.5}, {1, 1, 1}), makeBox({1.5, 1.5, 1.5}, {1, 1, 1}));
  const MeshDefects d = findDefects(m0);
  EXPECT_EQ(d.nonManifoldEdges, 0u);
  EXPECT_EQ(d.nonManifoldVertices, 1u);
  const std::string dir = checks::scratchDir("repair_corner");
  writeValidStl(m0, dir + "/two.stl", 25.4, "two boxes", 1e-3 * 25.4);
  EXPECT_EQ(checks::stlSlicerDefects(dir + "/two.stl"), "");
}

TEST(RepairMesh, CoincidentCopiesAreWeldedAgainByAnStlReader) {
  // Without separation the split is right by vertex index (an indexed format; the sheets
  // still touch along the edge, which is not a crossing: each box lies on one side of the
  // other's faces) but a reader of STL, which welds equal coordinates, sees the pinch again:
  // the writer must part the copies.
  TriangleMesh m = joined(makeBox({0.5, 0.5, 0.5}, {1, 1, 1}), makeBox({1.5, 1.5, 0.5}, {1, 1, 1}));
  const MeshRepair r = repairMesh(m, 0.0, /*countSelfIntersections=*/false);
  EXPECT_FALSE(r.after.any()) << r.after.describe();
  EXPECT_EQ(findDefects(m).selfIntersections, 0u);
  const std::string dir = checks::scratchDir("repair_coincident");
  writeStl(m, dir + "/coincident.stl");
  EXPECT_NE(checks::stlSlicerDefects(dir + "/coincident.stl"), "");
}

TEST(RepairMesh, AZeroAreaCapIsRemovedAndItsNeighbourSplitWithoutMovingTheSurface) {
  TriangleMesh m = checks::boxWithZeroAreaCap();
  const MeshDefects d = findDefects(m);
  EXPECT_EQ(d.zeroAreaTriangles, 1u);
  EXPECT_EQ(d.boundaryEdges + d.nonManifoldEdges + d.misorientedEdges, 0u);
  const TriangleMesh before = m;
  const MeshRepair r = repairMesh(m, 1e-3);
  EXPECT_FALSE(r.after.any()) << r.after.describe();
  EXPECT_EQ(r.splitTriangles, 1u);
  EXPECT_EQ(r.removedTriangles, 1u);
  EXPECT_EQ(m.triangles.size(), before.triangles.size());
  EXPECT_NEAR(m.signedVolume(), 1.0, 1e-12);
  EXPECT_EQ(largestMove(before, m), 0.0);
}

TEST(RepairMesh, ACapOnASliverIsRemovedWithTheSliver) {
  // The cap (M, Q, b)'s neighbour across its long edge is the sliver (b, a, M): splitting the
  // sliver at Q made a zero-area triangle whose own split gave the pair back, 16 passes long.
  const TriangleMesh box = makeBox({0, 0, 0}, {1, 1, 1});
  const double tol = zeroAreaTolerance(box.bounds());
  const Vec3 ab = box.vertices[box.triangles[0][1]] - box.vertices[box.triangles[0][0]];
  const TriangleMesh m0 = checks::boxWithCapOnASliver(4 * tol / length(ab));
  TriangleMesh m = m0;
  const MeshRepair r = repairOneZeroAreaTriangle(m);
  EXPECT_EQ(r.removedTriangles, 2u);
  EXPECT_EQ(r.splitTriangles, 2u);
  EXPECT_EQ(m.triangles.size(), m0.triangles.size());
  EXPECT_EQ(largestMove(m0, m), 0.0);
  EXPECT_EQ(largestMove(m, m0), 0.0);
  EXPECT_NEAR(m.signedVolume(), 1.0, 1e-9);
}

TEST(RepairMesh, ACapFoldedUnderAFinIsRemovedWithTheFold) {
  // Splitting the neighbour at the cap's middle vertex would use the edge from it to the
  // neighbour's far corner four times (fandisk in tiles at 0.002 in: the file was refused).
  const TriangleMesh m0 = checks::boxWithFoldedCap(1.0 / 64);
  TriangleMesh m = m0;
  const MeshRepair r = repairOneZeroAreaTriangle(m);
  EXPECT_EQ(r.splitTriangles, 1u);
  // What is left is the box with its first triangle fanned from c: no tip.
  EXPECT_EQ(m.triangles.size(), 14u);
  EXPECT_EQ(m.vertices.size(), 9u);
  EXPECT_EQ(largestMove(m0, m), 0.0);
  EXPECT_NEAR(m.signedVolume(), 1.0, 1e-12);
  const std::string dir = checks::scratchDir("repair_folded_cap");
  const MeshRepair w = writeValidStl(m0, dir + "/folded.stl", 1.0, "folded cap", 1e-3);
  size_t n = 0;
  EXPECT_EQ(checks::stlSlicerDefects(dir + "/folded.stl", &n), "");
  EXPECT_EQ(n, 14u);
  EXPECT_EQ(w.writtenTriangles, n);  // what a report gives as the file's
}

TEST(RepairMesh, ATriangleWithACollapsedEdgeIsDropped) {
  // A box whose top-face vertex v is doubled into v and v' at the same point, with the
  // triangle (v, v', w) between them: the needle is removed and v' merged into v.
  TriangleMesh m = makeBox({0, 0, 0}, {1, 1, 1});
  const auto t = m.triangles[0];
  const uint32_t v = t[0], w = t[1], vv = uint32_t(m.vertices.size());
  m.vertices.push_back(m.vertices[v]);
  m.triangles[0] = {vv, w, t[2]};
  for (size_t i = 1; i < m.triangles.size(); ++i)
    for (int k = 0; k < 3; ++k)
      if (m.triangles[i][k] == v && m.triangles[i][(k + 2) % 3] == w) m.triangles[i][k] = vv;
  m.triangles.push_back({v, w, vv});
  TriangleMesh r = m;
  const MeshRepair rep = repairMesh(r, 1e-3);
  EXPECT_GE(rep.before.zeroAreaTriangles, 1u);
  EXPECT_FALSE(rep.after.any()) << rep.after.describe();
  EXPECT_NEAR(r.signedVolume(), 1.0, 1e-12);
}

TEST(RepairMesh, AClusterOfTinyTrianglesIsCollapsedMovingTheSurfaceByLessThanTheirSize) {
  // 13 zero-area triangles, none of them a cap: splitting a neighbour at a middle vertex
  // only makes new tiny ones (the repair before edge collapses left 5 such on
  // 3dbenchy_gunwale at its own size).
  const TriangleMesh m0 = checks::boxWithTinyTriangles(3, 1e-7);
  const MeshDefects d = findDefects(m0);
  ASSERT_EQ(d.zeroAreaTriangles, 13u);
  ASSERT_FALSE(d.topological()) << d.describe();
  TriangleMesh m = m0;
  const MeshRepair r = repairMesh(m, 1e-3);
  EXPECT_FALSE(r.after.any()) << r.after.describe();
  EXPECT_GE(r.collapsedEdges, 1u);
  EXPECT_EQ(r.splitVertices, 0u);
  EXPECT_EQ(largestMove(m0, m), 0.0);   // every vertex is one of the old ones
  EXPECT_LE(largestMove(m, m0), 5e-7);  // and every old one is near one left
  EXPECT_NEAR(m.signedVolume(), 1.0, 1e-12);
  // And through the writer, read back independently.
  const std::string dir = checks::scratchDir("repair_tiny");
  writeValidStl(m0, dir + "/tiny.stl", 1.0, "tiny", 1e-3);
  EXPECT_EQ(checks::stlSlicerDefects(dir + "/tiny.stl"), "");
}

TEST(RepairMesh, AMeshWithAHoleIsNotWrittenAndTheDefectIsNamed) {
  TriangleMesh m = makeBox({0, 0, 0}, {1, 1, 1});
  m.triangles.pop_back();
  const std::string dir = checks::scratchDir("repair_hole");
  const std::string path = dir + "/open.stl";
  const std::string what =
      checks::refusal([&] { writeValidStl(m, path, 1.0, "open", 1e-3); }, "an open mesh");
  EXPECT_NE(what.find(path), std::string::npos) << what;
  EXPECT_NE(what.find("3 boundary edges"), std::string::npos) << what;
  EXPECT_FALSE(fs::exists(path));
}

TEST(RepairMesh, CrossingTrianglesAreNotWrittenUnlessTheCheckIsOff) {
  // Two closed boxes, one through the other: every defect count but the crossings is 0, and
  // the repair moves no geometry, so the writer refuses the mesh; uncounted, it writes it.
  const TriangleMesh m =
      joined(makeBox({0, 0, 0}, {1, 1, 1}), makeBox({0.5, 0.3, 0.2}, {1, 1, 1}, 20));
  const MeshDefects d = findDefects(m);
  ASSERT_FALSE(d.repairable()) << d.describe();
  ASSERT_GT(d.selfIntersections, 0u);
  const std::string dir = checks::scratchDir("repair_crossing");
  const std::string path = dir + "/crossing.stl";
  const std::string what = checks::refusal([&] { writeValidStl(m, path, 1.0, "crossing", 1e-3); },
                                           "a self-intersecting mesh");
  EXPECT_NE(what.find(path), std::string::npos) << what;
  EXPECT_NE(what.find(std::to_string(d.selfIntersections) + " self-intersecting triangle pair"),
            std::string::npos)
      << what;
  EXPECT_FALSE(fs::exists(path));
  // The refusal carries the counts, for a report.
  try {
    writeValidStl(m, path, 1.0, "crossing", 1e-3);
    ADD_FAILURE() << "written";
  } catch (const MeshRefused& e) {
    EXPECT_EQ(e.repair().before.selfIntersections, d.selfIntersections);
    EXPECT_EQ(e.repair().after.selfIntersections, d.selfIntersections);
    EXPECT_TRUE(e.repair().after.selfIntersectionsCounted);
  }
  const MeshRepair w = writeValidStl(m, path, 1.0, "crossing", 1e-3,
                                     /*countSelfIntersections=*/false);
  EXPECT_FALSE(w.after.selfIntersectionsCounted);
  size_t n = 0;
  EXPECT_EQ(checks::stlSlicerDefects(path, &n), "");
  EXPECT_EQ(n, 24u);
}

TEST(RepairMesh, PointsAreCheckedAsTheFloatFileStoresThem) {
  // GCC 12.2 at -O2 folded double(float(d)) of x and y away (only z was rounded), so the
  // writers' checks read points the file does not hold. The truth here: each coordinate
  // through a volatile float, which no optimizer may skip.
  auto stored = [](double d) {
    volatile float f = float(d);
    return double(f);
  };
  TriangleMesh m = makeBox({9.67491140339, -5.39395670172, 0.421572220223}, {1e-3, 2e-3, 3e-3});
  for (Vec3& v : m.vertices) v = v + Vec3{1e-9, -3e-9, 7e-10};  // off the float grid
  for (const double scale : {1.0, 25.4}) {
    const TriangleMesh w = roundedAsWritten(m, scale);
    ASSERT_EQ(w.vertices.size(), m.vertices.size());
    for (size_t i = 0; i < m.vertices.size(); ++i) {
      const Vec3 p = m.vertices[i] * scale, q = roundedToFloat(p);
      for (int k = 0; k < 3; ++k) {
        EXPECT_EQ(w.vertices[i][k], stored(p[k])) << "vertex " << i << " axis " << k;
        EXPECT_EQ(q[k], stored(p[k])) << "vertex " << i << " axis " << k;
        EXPECT_NE(q[k], p[k]) << "vertex " << i << " axis " << k;  // it did move
      }
    }
  }
}

TEST(RepairMesh, DefectsAreDescribedInWords) {
  MeshDefects d;
  EXPECT_EQ(d.describe(), "no defects");
  d.nonManifoldEdges = 8;
  d.zeroAreaTriangles = 1;
  EXPECT_EQ(d.describe(), "8 non-manifold edges, 1 zero-area triangle");
}

}  // namespace
