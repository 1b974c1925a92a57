// The streamed STL (mesh/stl_stream.h) against the whole-mesh writer (writeValidStl) and an
// independent reading of the file (checks::stlSlicerDefects): meshes cut into tiles by their
// triangles' centroid columns, as a tiled compensate() cuts its toolpath, with pinches and
// zero-area triangles on the seams.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "helpers/defect_fixtures.h"
#include "helpers/mesh_checks.h"
#include "nuoffset/mesh/primitives.h"
#include "nuoffset/mesh/repair_mesh.h"
#include "nuoffset/mesh/stl_stream.h"
#include "nuoffset/mesh/write_stl.h"

namespace {

using namespace nuoffset;
namespace fs = std::filesystem;

/// Square XY tiles of side @a side from @a origin, @a n x @a n of them.
struct Tiling {
  Vec3 origin;
  double side = 1;
  int n = 1;
  Box3 tile(int ix, int iy) const {
    Box3 b;
    b.min = {origin.x + ix * side, origin.y + iy * side, -HUGE_VAL};
    b.max = {origin.x + (ix + 1) * side, origin.y + (iy + 1) * side, HUGE_VAL};
    return b;
  }
  int column(double v, double o) const {
    return std::min(n - 1, std::max(0, int(std::floor((v - o) / side))));
  }
};

double distanceXY(const Vec3& p, const Box3& b) {
  const double dx = std::fmax(0.0, std::fmax(b.min.x - p.x, p.x - b.max.x));
  const double dy = std::fmax(0.0, std::fmax(b.min.y - p.y, p.y - b.max.y));
  return std::hypot(dx, dy);
}

/// @a mesh's triangles by the tile of their centroid, in rows of x within y; @a reach gets
/// the farthest a vertex lies from its triangle's tile.
std::vector<TriangleMesh> piecesOf(const TriangleMesh& mesh, const Tiling& tiling, double& reach) {
  std::vector<TriangleMesh> pieces(size_t(tiling.n * tiling.n));
  std::vector<std::vector<uint32_t>> remap(pieces.size(),
                                           std::vector<uint32_t>(mesh.vertices.size(), UINT32_MAX));
  reach = 0;
  for (const auto& t : mesh.triangles) {
    const Vec3 c = (mesh.vertices[t[0]] + mesh.vertices[t[1]] + mesh.vertices[t[2]]) / 3.0;
    const int ix = tiling.column(c.x, tiling.origin.x), iy = tiling.column(c.y, tiling.origin.y);
    const size_t i = size_t(iy * tiling.n + ix);
    std::array<uint32_t, 3> tri;
    for (int k = 0; k < 3; ++k) {
      uint32_t& m = remap[i][t[k]];
      if (m == UINT32_MAX) {
        m = uint32_t(pieces[i].vertices.size());
        pieces[i].vertices.push_back(mesh.vertices[t[k]]);
      }
      tri[k] = m;
      reach = std::max(reach, distanceXY(mesh.vertices[t[k]], tiling.tile(ix, iy)));
    }
    pieces[i].triangles.push_back(tri);
  }
  return pieces;
}

/// Stream @a mesh to @a path tile by tile. \return the stream's repair; @a largest gets its
/// largest window.
MeshRepair streamInTiles(const TriangleMesh& mesh, const Tiling& tiling, const std::string& path,
                         double separation, size_t* largest = nullptr,
                         bool countSelfIntersections = true) {
  double reach = 0;
  const std::vector<TriangleMesh> pieces = piecesOf(mesh, tiling, reach);
  ValidStlStream::Options o;
  o.header = "stream test";
  o.separation = separation;
  o.zeroAreaTolerance = zeroAreaTolerance(mesh.bounds());
  o.margin = reach * 1.001 + 1e-9;
  o.volumeOrigin = mesh.bounds().center();
  o.countSelfIntersections = countSelfIntersections;
  ValidStlStream stream(path, o);
  for (int iy = 0; iy < tiling.n; ++iy)
    for (int ix = 0; ix < tiling.n; ++ix) {
      std::vector<Box3> pending;
      for (int jy = iy; jy < tiling.n; ++jy)
        for (int jx = 0; jx < tiling.n; ++jx)
          if (jy > iy || jx > ix) pending.push_back(tiling.tile(jx, jy));
      stream.add(pieces[size_t(iy * tiling.n + ix)], pending);
    }
  EXPECT_EQ(stream.pieceTriangles(), mesh.triangles.size());
  EXPECT_NEAR(stream.signedVolume(), mesh.signedVolume(), 1e-9 * std::fabs(mesh.signedVolume()));
  if (largest) *largest = stream.largestWindow();
  return stream.finish();
}

/// The 36-byte corner records of a binary STL, sorted (the triangles as a set).
std::vector<std::string> sortedRecords(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), {});
  EXPECT_GE(bytes.size(), 84u);
  uint32_t n = 0;
  std::memcpy(&n, bytes.data() + 80, 4);
  EXPECT_EQ(bytes.size(), 84u + 50u * n);
  std::vector<std::string> out;
  for (uint32_t i = 0; i < n; ++i) out.emplace_back(bytes.data() + 84 + 50 * i + 12, 36);
  std::sort(out.begin(), out.end());
  return out;
}

void expectSameDefects(const MeshDefects& a, const MeshDefects& b) {
  EXPECT_EQ(a.boundaryEdges, b.boundaryEdges);
  EXPECT_EQ(a.nonManifoldEdges, b.nonManifoldEdges);
  EXPECT_EQ(a.misorientedEdges, b.misorientedEdges);
  EXPECT_EQ(a.nonManifoldVertices, b.nonManifoldVertices);
  EXPECT_EQ(a.zeroAreaTriangles, b.zeroAreaTriangles);
  EXPECT_EQ(a.selfIntersections, b.selfIntersections);
}

TEST(ValidStlStream, ASphereInSixteenTilesIsTheWholeWritersTrianglesHoldingAFewTilesAtATime) {
  const TriangleMesh sphere = makeSphere({0, 0, 0}, 1.0, 6);  // 81,920 triangles
  const std::string dir = checks::scratchDir("stl_stream_sphere");
  size_t largest = 0;
  const MeshRepair r =
      streamInTiles(sphere, {{-1.0, -1.0, 0}, 0.5, 4}, dir + "/tiles.stl", 1e-3, &largest);
  const MeshRepair w = writeValidStl(sphere, dir + "/whole.stl", 1.0, "stream test", 1e-3);
  EXPECT_FALSE(r.before.any()) << r.before.describe();
  EXPECT_FALSE(r.after.any()) << r.after.describe();
  EXPECT_TRUE(r.before.selfIntersectionsCounted);
  expectSameDefects(r.before, w.before);
  size_t n = 0;
  EXPECT_EQ(checks::stlSlicerDefects(dir + "/tiles.stl", &n), "");
  EXPECT_EQ(n, sphere.triangles.size());
  EXPECT_EQ(sortedRecords(dir + "/tiles.stl"), sortedRecords(dir + "/whole.stl"));
  // A row of tiles and the seam's fringe, not the sphere.
  EXPECT_LT(largest, sphere.triangles.size() / 2);
  EXPECT_GT(largest, 0u);
}

TEST(ValidStlStream, PinchesOnTheSeamsAreFoundOnceAndRepairedAsTheWholeWriterDoes) {
  // A checkerboard of unit cubes: neighbours touch along vertical edges, which the tiles'
  // seams pass through, and cubes across a diagonal share those edges' end vertices.
  TriangleMesh board;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      if ((i + j) % 2) continue;
      const TriangleMesh cube = makeBox({i + 0.5, j + 0.5, 0.5}, {1, 1, 1});
      checks::appendMesh(board, cube);
    }
  weldExactDuplicates(board);
  const MeshDefects whole = findDefects(board);
  ASSERT_EQ(whole.nonManifoldEdges, 9u);  // the 3 x 3 inner lattice points' edges
  const std::string dir = checks::scratchDir("stl_stream_board");
  const MeshRepair r = streamInTiles(board, {{0, 0, 0}, 1.0, 4}, dir + "/tiles.stl", 1e-3);
  const MeshRepair w = writeValidStl(board, dir + "/whole.stl", 1.0, "stream test", 1e-3);
  expectSameDefects(r.before, w.before);
  EXPECT_FALSE(r.after.topological()) << r.after.describe();
  EXPECT_EQ(r.splitVertices, w.splitVertices);
  size_t n = 0;
  EXPECT_EQ(checks::stlSlicerDefects(dir + "/tiles.stl", &n), "");
  EXPECT_EQ(n, board.triangles.size());
}

TEST(ValidStlStream, AZeroAreaCapOnASeamIsRemovedWithItsNeighbourSplit) {
  const TriangleMesh m = checks::boxWithZeroAreaCap();
  const std::string dir = checks::scratchDir("stl_stream_cap");
  const MeshRepair r = streamInTiles(m, {{-0.5, -0.5, 0}, 0.5, 2}, dir + "/tiles.stl", 1e-3);
  EXPECT_EQ(r.before.zeroAreaTriangles, 1u);
  EXPECT_EQ(r.removedTriangles, 1u);
  EXPECT_EQ(r.splitTriangles, 1u);
  EXPECT_FALSE(r.after.any()) << r.after.describe();
  size_t n = 0;
  EXPECT_EQ(checks::stlSlicerDefects(dir + "/tiles.stl", &n), "");
  EXPECT_EQ(n, m.triangles.size());
}

TEST(ValidStlStream, AClusterOfTinyTrianglesIsCollapsedAsTheWholeMeshWriterDoes) {
  const TriangleMesh m = checks::boxWithTinyTriangles(3, 1e-7);
  const std::string dir = checks::scratchDir("stl_stream_tiny");
  const MeshRepair r = streamInTiles(m, {{-0.5, -0.5, 0}, 0.5, 2}, dir + "/tiles.stl", 1e-3);
  const MeshRepair w = writeValidStl(m, dir + "/whole.stl", 1.0, "whole", 1e-3);
  EXPECT_EQ(r.before.zeroAreaTriangles, 13u);
  EXPECT_GE(r.collapsedEdges, 1u);
  EXPECT_FALSE(r.after.any()) << r.after.describe();
  EXPECT_EQ(r.collapsedEdges, w.collapsedEdges);
  EXPECT_EQ(r.removedTriangles, w.removedTriangles);
  size_t n = 0, nw = 0;
  EXPECT_EQ(checks::stlSlicerDefects(dir + "/tiles.stl", &n), "");
  EXPECT_EQ(checks::stlSlicerDefects(dir + "/whole.stl", &nw), "");
  EXPECT_EQ(n, nw);
  // Each writer's count of what it wrote is the file's (fewer than the mesh's: removed).
  EXPECT_EQ(r.writtenTriangles, n);
  EXPECT_EQ(w.writtenTriangles, nw);
  EXPECT_LT(n, m.triangles.size());
}

TEST(ValidStlStream, AnOpenMeshIsNotWrittenAndTheDefectIsNamed) {
  TriangleMesh m = makeSphere({0, 0, 0}, 1.0, 3);
  m.triangles.erase(m.triangles.begin() + 7);
  const std::string dir = checks::scratchDir("stl_stream_open");
  const std::string path = dir + "/open.stl";
  const std::string what = checks::refusal(
      [&] {
        streamInTiles(m, {{-1, -1, 0}, 1.0, 2}, path, 1e-3);
      },
      "an open mesh");
  EXPECT_NE(what.find(path), std::string::npos) << what;
  EXPECT_NE(what.find("3 boundary edges"), std::string::npos) << what;
  EXPECT_FALSE(fs::exists(path));
  EXPECT_TRUE(fs::is_empty(dir)) << "a temporary was left behind";
}

TEST(ValidStlStream, SpheresCrossingOnTheSeamsAreNotWrittenUnlessTheCheckIsOff) {
  // Two closed spheres, one through the other, their crossing curve cut by every seam: the
  // stream counts what findDefects counts and refuses the file as writeValidStl does.
  TriangleMesh m = makeSphere({0, 0, 0}, 1.0, 4);
  const TriangleMesh b = makeSphere({0.4, 0.3, 0.2}, 0.8, 4);
  checks::appendMesh(m, b);
  const MeshDefects d = findDefects(m);
  ASSERT_FALSE(d.repairable()) << d.describe();
  ASSERT_GT(d.selfIntersections, 0u);
  const std::string dir = checks::scratchDir("stl_stream_crossing");
  const std::string path = dir + "/crossing.stl";
  const Tiling tiling{{-1.2, -1.2, 0}, 0.6, 4};
  const std::string what =
      checks::refusal([&] { streamInTiles(m, tiling, path, 1e-3); }, "a self-intersecting mesh");
  EXPECT_NE(what.find(path), std::string::npos) << what;
  EXPECT_NE(what.find(std::to_string(d.selfIntersections) + " self-intersecting triangle pairs"),
            std::string::npos)
      << what;
  EXPECT_FALSE(fs::exists(path));
  EXPECT_TRUE(fs::is_empty(dir)) << "a temporary was left behind";
  const MeshRepair r = streamInTiles(m, tiling, path, 1e-3, nullptr, /*count=*/false);
  EXPECT_FALSE(r.after.selfIntersectionsCounted);
  size_t n = 0;
  EXPECT_EQ(checks::stlSlicerDefects(path, &n), "");
  EXPECT_EQ(n, m.triangles.size());
}

TEST(ValidStlStream, APieceReachingASettledVertexIsALogicErrorAndAnUnfinishedStreamWritesNothing) {
  // The first quarter of a sphere given with only its x neighbour pending: its vertices on
  // the y seam settle, and those next to the x seam's open ones stay in the window, where the
  // quarter across the y seam reaches them.
  const TriangleMesh sphere = makeSphere({0, 0, 0}, 1.0, 4);
  const Tiling tiling{{-1, -1, 0}, 1.0, 2};
  double reach = 0;
  const std::vector<TriangleMesh> quarters = piecesOf(sphere, tiling, reach);
  const std::string dir = checks::scratchDir("stl_stream_settled");
  const std::string path = dir + "/s.stl";
  {
    ValidStlStream::Options o;
    o.margin = reach;
    ValidStlStream stream(path, o);
    stream.add(quarters[0], {tiling.tile(1, 0)});
    EXPECT_THROW(stream.add(quarters[2], {}), std::logic_error);
  }
  EXPECT_FALSE(fs::exists(path));
  EXPECT_TRUE(fs::is_empty(dir)) << "a temporary was left behind";
}

TEST(ValidStlStream, APieceReachingWrittenTrianglesLeavesBoundaryEdgesAndNoFile) {
  // Nothing declared pending after the first quarter: all of it is written and leaves the
  // window, so the next quarter cannot meet it; its seam edges are boundary edges.
  const TriangleMesh sphere = makeSphere({0, 0, 0}, 1.0, 3);
  const Tiling tiling{{-1, -1, 0}, 1.0, 2};
  double reach = 0;
  const std::vector<TriangleMesh> quarters = piecesOf(sphere, tiling, reach);
  const std::string dir = checks::scratchDir("stl_stream_written");
  const std::string path = dir + "/s.stl";
  ValidStlStream::Options o;
  o.margin = reach;
  ValidStlStream stream(path, o);
  for (const TriangleMesh& q : quarters) stream.add(q, {});
  const std::string what = checks::refusal([&] { stream.finish(); }, "tiles that do not meet");
  EXPECT_NE(what.find("boundary edges"), std::string::npos) << what;
  EXPECT_FALSE(fs::exists(path));
}

}  // namespace
