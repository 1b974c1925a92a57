// Mesh reading (all formats, bad files) and validation (defects refused or counted).
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

#include "helpers/mesh_checks.h"
#include "nuoffset/errors.h"
#include "nuoffset/mesh/primitives.h"
#include "nuoffset/mesh/read_mesh.h"
#include "nuoffset/mesh/validate_mesh.h"
#include "nuoffset/mesh/write_stl.h"

using namespace nuoffset;
namespace fs = std::filesystem;

namespace {

std::string dir() {
  // One folder per process: CTest runs the tests of this file in parallel processes.
  static const std::string d = checks::scratchDir("mesh_io_" + std::to_string(::getpid()));
  return d;
}
std::string writeText(const std::string& name, const std::string& text) {
  const std::string p = dir() + "/" + name;
  std::ofstream(p, std::ios::binary) << text;
  return p;
}
std::string errorOf(const std::string& path) {
  try {
    const TriangleMesh m = readMesh(path);
    validateMesh(m, path);
  } catch (const BadInput& e) {
    return e.what();
  }
  return "";
}

const TriangleMesh kBox = makeBox({1, 2, 3}, {1, 2, 3}, 0);

TEST(ReadMesh, BinaryStlRoundTrip) {
  const std::string p = dir() + "/box.stl";
  writeStl(kBox, p);
  const TriangleMesh m = readMesh(p);
  EXPECT_EQ(m.triangles.size(), 12u);
  EXPECT_EQ(m.vertices.size(), 8u);  // welded
  EXPECT_NEAR(m.signedVolume(), 6.0, 1e-5);
  EXPECT_EQ(checks::watertightOutward(m), "");
}

TEST(ReadMesh, BinaryStlWhoseHeaderStartsWithSolid) {
  const std::string p = dir() + "/solid_header.stl";
  writeStl(kBox, p);
  {
    std::fstream f(p, std::ios::in | std::ios::out | std::ios::binary);
    f.write("solid trap", 10);
  }
  const TriangleMesh m = readMesh(p);
  EXPECT_EQ(m.triangles.size(), 12u);
  EXPECT_NEAR(m.signedVolume(), 6.0, 1e-5);
}

std::string asciiStl(const TriangleMesh& m) {
  std::string s = "solid test\n";
  for (const auto& t : m.triangles) {
    s += "facet normal 0 0 0\n outer loop\n";
    for (auto i : t) {
      const Vec3& v = m.vertices[i];
      s += "  vertex " + std::to_string(v.x) + " " + std::to_string(v.y) + " " +
           std::to_string(v.z) + "\n";
    }
    s += " endloop\nendfacet\n";
  }
  return s + "endsolid test\n";
}

TEST(ReadMesh, AsciiStlObjPlyOffAgree) {
  const TriangleMesh stl = readMesh(writeText("box_ascii.stl", asciiStl(kBox)));
  std::string obj,
      off = "OFF\n8 12 0\n",
      ply =
          "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\nproperty "
          "float z\nelement face 12\nproperty list uchar int vertex_indices\nend_header\n";
  for (const auto& v : kBox.vertices) {
    const std::string xyz =
        std::to_string(v.x) + " " + std::to_string(v.y) + " " + std::to_string(v.z) + "\n";
    obj += "v " + xyz;
    off += xyz;
    ply += xyz;
  }
  for (const auto& t : kBox.triangles) {
    obj += "f " + std::to_string(t[0] + 1) + " " + std::to_string(t[1] + 1) + " " +
           std::to_string(t[2] + 1) + "\n";
    const std::string idx = "3 " + std::to_string(t[0]) + " " + std::to_string(t[1]) + " " +
                            std::to_string(t[2]) + "\n";
    off += idx;
    ply += idx;
  }
  for (const auto& [name, text] :
       {std::pair<std::string, std::string>{"box.obj", obj}, {"box.off", off}, {"box.ply", ply}}) {
    const TriangleMesh m = readMesh(writeText(name, text));
    EXPECT_EQ(m.triangles.size(), 12u) << name;
    EXPECT_NEAR(m.signedVolume(), stl.signedVolume(), 1e-9) << name;
    EXPECT_EQ(checks::watertightOutward(m), "") << name;
  }
  EXPECT_NEAR(stl.signedVolume(), 6.0, 1e-5);
}

TEST(ReadMesh, BadFilesAreRefusedWithTheirName) {
  const std::string empty = writeText("empty.stl", "");
  EXPECT_NE(errorOf(empty).find("empty"), std::string::npos);
  EXPECT_NE(errorOf(dir() + "/missing.stl").find("no such file"), std::string::npos);
  // Truncated mid-triangle.
  const std::string full = dir() + "/full.stl";
  writeStl(kBox, full);
  fs::copy_file(full, dir() + "/trunc.stl", fs::copy_options::overwrite_existing);
  fs::resize_file(dir() + "/trunc.stl", 84 + 50 * 5 + 20);
  EXPECT_NE(errorOf(dir() + "/trunc.stl").find("trunc.stl"), std::string::npos);
  // A header claiming 10^9 triangles must not allocate them.
  {
    std::fstream f(dir() + "/trunc.stl", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(80);
    const uint32_t n = 1000000000u;
    f.write(reinterpret_cast<const char*>(&n), 4);
  }
  EXPECT_NE(errorOf(dir() + "/trunc.stl").find("claims 1000000000 triangles"), std::string::npos);
  EXPECT_NE(
      errorOf(writeText("garbage.stl",
                        "solid x\nfacet normal 0 0 1\n outer loop\n vertex 1 2 3\n vertex 1 x 2\n"))
          .find("malformed"),
      std::string::npos);
  EXPECT_NE(errorOf(writeText("noend.stl",
                              "solid x\nfacet normal 0 0 1\n outer loop\n vertex 0 0 0\n vertex 1 "
                              "0 0\n vertex 0 1 0\nendfacet\n"))
                .find("malformed"),
            std::string::npos);
  EXPECT_NE(errorOf(writeText("bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n")).find("bad.obj"),
            std::string::npos);
  EXPECT_NE(errorOf(writeText("bad.xyz", "1 2 3")).find("unsupported"), std::string::npos);
}

TEST(ReadMesh, ObjPlyOffDefectsAreRefusedWithTheDefectNamed) {
  const std::string v = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n";
  const std::string plyHead =
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
      "property float z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n";
  const std::string plyBody = "0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
  const std::pair<std::string, std::string> files[][2] = {
      {{"zero.obj", v + "f 0 1 2\n"}, {"index 0", ""}},
      {{"neg.obj", v + "f -1 -2 -9\n"}, {"out of range", ""}},
      {{"range.obj", v + "f 1 2 9\n"}, {"index 9 is out of range", ""}},
      {{"word.obj", v + "f 1 x 2\n"}, {"not an integer", ""}},
      {{"few.ply", plyHead + "0 0 0\n1 0 0\n3 0 2 1\n"},
       {"ends before the declared 4 vertices", ""}},
      {{"many.ply",
        "ply\nformat ascii 1.0\nelement vertex 400000000\nproperty float x\n"
        "property float y\nproperty float z\nelement face 1\nproperty list uchar "
        "int vertex_indices\nend_header\n0 0 0\n"},
       {"more than the file", ""}},
      {{"idx.ply", plyHead + "0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 7\n3 0 1 3\n3 0 3 2\n3 1 2 3\n"},
       {"out of range", ""}},
      {{"nul.ply", std::string("ply\nformat ascii \0 1.0\n", 24) + plyHead.substr(21) + plyBody},
       {"control characters", ""}},
      {{"count.off", "OFF\n9 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n"}, {"declares 9 vertices", ""}},
      {{"range.off", "OFF\n4 1 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 4\n"}, {"out of range", ""}},
  };
  for (const auto& f : files) {
    const std::string err = errorOf(writeText(f[0].first, f[0].second));
    EXPECT_NE(err.find(f[0].first), std::string::npos) << err;
    EXPECT_NE(err.find(f[1].first), std::string::npos) << f[0].first << ": " << err;
  }
  // Negative OBJ indices count back from the last vertex and are accepted.
  EXPECT_EQ(readMesh(writeText("rel.obj", v + "f -4 -2 -3\nf -4 -3 -1\nf -4 -1 -2\nf -3 -2 -1\n"))
                .triangles.size(),
            4u);
  EXPECT_EQ(readMesh(writeText("ok.ply", plyHead + plyBody)).triangles.size(), 4u);
}

TEST(ValidateMesh, OpenMeshIsRefusedWithCounts) {
  TriangleMesh open = kBox;
  open.triangles.pop_back();
  try {
    validateMesh(open, "open.stl");
    FAIL();
  } catch (const BadInput& e) {
    EXPECT_NE(std::string(e.what()).find("3 boundary edges in 1 hole"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("open.stl"), std::string::npos);
  }
  TriangleMesh tri;
  tri.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  tri.triangles = {{0, 1, 2}};
  EXPECT_THROW(validateMesh(tri, "tri"), BadInput);
}

TEST(ValidateMesh, NonManifoldEdgesAreRefused) {
  TriangleMesh m = kBox;
  m.triangles.push_back(m.triangles[0]);  // a third face on three edges
  try {
    validateMesh(m, "nm");
    FAIL();
  } catch (const BadInput& e) {
    EXPECT_NE(std::string(e.what()).find("3 non-manifold edges"), std::string::npos) << e.what();
  }
}

TEST(ValidateMesh, NonFiniteAndZeroVolumeAreRefused) {
  TriangleMesh m = kBox;
  m.vertices[3].x = NAN;
  EXPECT_THROW(validateMesh(m, "nan"), BadInput);
  m = kBox;
  m.vertices[5].z = INFINITY;
  EXPECT_THROW(validateMesh(m, "inf"), BadInput);
  TriangleMesh flat = kBox;
  for (auto& v : flat.vertices) v.z = 0;  // closed, but all triangles degenerate or flat
  EXPECT_THROW(validateMesh(flat, "flat"), BadInput);
}

TEST(ValidateMesh, WindingDefectsAreAcceptedWithWarnings) {
  TriangleMesh m = kBox;
  std::swap(m.triangles[0][1], m.triangles[0][2]);
  const auto r = validateMesh(m, "flipped");
  EXPECT_EQ(r.topology.misorientedEdges, 3u);
  EXPECT_FALSE(r.warnings.empty());
  TriangleMesh inv = kBox;
  inv.flip();
  const auto r2 = validateMesh(inv, "inside-out");
  EXPECT_TRUE(r2.insideOut);
  EXPECT_NEAR(r2.volume, 6.0, 1e-9);
}

TEST(ValidateMesh, SelfIntersectionsAreCounted) {
  TriangleMesh two = makeBox({0, 0, 0}, {1, 1, 1}, 0);
  const TriangleMesh b = makeBox({0.5, 0.5, 0.5}, {1, 1, 1}, 10);
  checks::appendMesh(two, b);
  const auto r = validateMesh(two, "two");
  EXPECT_GT(r.selfIntersections, 0u);
  EXPECT_EQ(countSelfIntersections(makeSphere({0, 0, 0}, 1, 3)), 0u);
  EXPECT_EQ(countSelfIntersections(makeFrame({0, 0, 0}, {1, 1, 1}, 0.4)), 0u);
}

namespace {
/// @a a with @a b appended (one soup).
TriangleMesh joined(TriangleMesh a, const TriangleMesh& b) {
  checks::appendMesh(a, b);
  return a;
}
}  // namespace

// The grid (each pair tested once, in the lowest cell of the boxes' overlap) finds exactly
// the pairs that testing every pair on its own finds: spheres through each other (small
// triangles, many per cell) and a big box through a fine sphere (faces over many cells).
TEST(ValidateMesh, SelfIntersectingPairsEqualEveryPairTestedAlone) {
  const TriangleMesh cases[] = {
      joined(makeSphere({0, 0, 0}, 1, 2), makeSphere({0.7, 0.3, 0.2}, 0.8, 2)),
      joined(makeBox({0, 0, 0}, {2, 2, 0.5}, 17), makeSphere({0.3, 0.2, 0.1}, 0.4, 3))};
  for (const TriangleMesh& m : cases) {
    std::vector<std::array<uint32_t, 2>> alone;
    for (uint32_t a = 0; a < m.triangles.size(); ++a)
      for (uint32_t b = a + 1; b < m.triangles.size(); ++b) {
        const std::vector<uint32_t> two{a, b};
        if (!selfIntersectingPairs(m, &two).empty()) alone.push_back({a, b});
      }
    ASSERT_GT(alone.size(), 20u);
    EXPECT_EQ(selfIntersectingPairs(m), alone);
  }
}

namespace {
/// Two triangles, as float STL stores them (coordinates rounded to float).
TriangleMesh twoFloatTriangles(const std::array<Vec3, 6>& v) {
  TriangleMesh m;
  for (const Vec3& p : v)
    m.vertices.push_back({double(float(p.x)), double(float(p.y)), double(float(p.z))});
  m.triangles = {{0, 1, 2}, {3, 4, 5}};
  return m;
}
}  // namespace

// Rounding to float moves a vertex by up to half a unit in its last place, so nearly coplanar
// neighbours that do not touch must not be found crossing, while a true crossing at a small
// angle still is. The first two are toolpaths' triangles. The demo frame at -7, 0 turned 45
// degrees at 0.004 in (inches) had 1,599 such pairs found crossing without a rounding
// tolerance; thingi10k_99865 (mm) had 309 with a plane tolerance alone, no check that the
// two segments lie on one line.
TEST(ValidateMesh, SelfIntersectionsIgnoreFloatRoundingButNotSmallAngleCrossings) {
  const double h = 0.004;
  // Their xy projections are disjoint (a voxel apart at y = -21.5 h): they cannot cross.
  const TriangleMesh gap =
      twoFloatTriangles({Vec3{-1899.500012 * h, -21.500001 * h, 3.651463 * h},
                         Vec3{-1898.499966 * h, -22.500001 * h, 3.651561 * h},
                         Vec3{-1899.500012 * h, -22.500001 * h, 3.651462 * h},
                         Vec3{-1899.500012 * h, -20.500001 * h, 3.651464 * h},
                         Vec3{-1898.499966 * h, -20.500001 * h, 3.651563 * h},
                         Vec3{-1898.499966 * h, -21.500001 * h, 3.651562 * h}});
  EXPECT_EQ(countSelfIntersections(gap), 0u);
  // Nearly parallel (0.1 degree), a voxel apart: points near both planes fill a slab.
  const double mm = 0.005;
  const TriangleMesh slab =
      twoFloatTriangles({Vec3{-65263.580322 * mm, -53892.218018 * mm, 446.225214 * mm},
                         Vec3{-65285.430908 * mm, -53876.129150 * mm, 424.412489 * mm},
                         Vec3{-65267.187500 * mm, -53880.169678 * mm, 417.207766 * mm},
                         Vec3{-65270.898438 * mm, -53896.191406 * mm, 464.290094 * mm},
                         Vec3{-65288.983154 * mm, -53892.242432 * mm, 471.613169 * mm},
                         Vec3{-65292.620850 * mm, -53880.206299 * mm, 442.576408 * mm}});
  EXPECT_EQ(countSelfIntersections(slab), 0u);
  // A triangle in the plane z = c, and one in the plane z = c + t (y - y0), turned 0.5 degree
  // about the line y = y0 of the first, which crosses both (a segment a size long): at the
  // platform's far corner, a few voxels and half an inch wide.
  const double c = 0.5, x0 = 14.0, y0 = 12.0, t = std::tan(0.5 * M_PI / 180);
  for (const double size : {4 * h, 0.5}) {
    const TriangleMesh crossing = twoFloatTriangles(
        {Vec3{x0 - size, y0 - size, c}, Vec3{x0 + size, y0 - size, c}, Vec3{x0, y0 + size, c},
         Vec3{x0 - size, y0 - 0.5 * size, c - 0.5 * t * size},
         Vec3{x0 + size, y0 - 0.5 * size, c - 0.5 * t * size}, Vec3{x0, y0 + size, c + t * size}});
    EXPECT_EQ(countSelfIntersections(crossing), 1u) << "size " << size;
  }
  // Two faces of a crease, 90 degrees apart, whose edges lie along the crease and overlap
  // there without a shared vertex: they touch, each on one side of the other's plane, and do
  // not cross. The same pair with the second face carried on through the first does.
  const double z = 0.25;
  const TriangleMesh crease = twoFloatTriangles(
      {Vec3{x0, y0, z}, Vec3{x0 + 0.01, y0, z}, Vec3{x0 + 0.005, y0 + 0.01, z},
       Vec3{x0 + 0.004, y0, z}, Vec3{x0 + 0.014, y0, z + 0.01}, Vec3{x0 + 0.009, y0, z}});
  EXPECT_EQ(countSelfIntersections(crease), 0u);
  const TriangleMesh through = twoFloatTriangles(
      {Vec3{x0, y0, z}, Vec3{x0 + 0.01, y0, z}, Vec3{x0 + 0.005, y0 + 0.01, z},
       Vec3{x0 + 0.004, y0 + 0.002, z - 0.005}, Vec3{x0 + 0.014, y0 + 0.002, z + 0.01},
       Vec3{x0 + 0.009, y0 + 0.002, z - 0.005}});
  EXPECT_EQ(countSelfIntersections(through), 1u);
  // A fold: a face turned over onto another, 6 ulps above it, their edges crossing. Written,
  // it lies within the coplanar tolerance (8 ulps) and counts; the untangling test (4 ulps
  // across) must find it too, or a pair it passed would be refused once written.
  const double ulp = double(std::numeric_limits<float>::epsilon()) * (x0 + 0.02);
  const double above = z + 6 * ulp;
  TriangleMesh fold;
  fold.vertices = {{x0, y0, z},
                   {x0 + 0.01, y0, z},
                   {x0 + 0.005, y0 + 0.01, z},
                   {x0 + 0.005, y0 - 0.004, above},
                   {x0 + 0.002, y0 + 0.006, above},
                   {x0 + 0.012, y0 + 0.006, above}};
  fold.triangles = {{0, 1, 2}, {3, 4, 5}};
  EXPECT_EQ(selfIntersectingPairs(fold).size(), 1u);
  EXPECT_EQ(selfIntersectingPairs(fold, nullptr, kUnroundedCrossing).size(), 1u);
}

TEST(ValidateMesh, SharedBadModels) {
  const std::string models = checks::sharedModels();
  if (models.empty()) GTEST_SKIP() << "../shared/models is absent; skipping the shared corpus";
  struct Case {
    const char* file;
    const char* refusal;  // nullptr = accepted
  };
  const Case cases[] = {
      {"bad/hourglass_missing_facet.stl", "3 boundary edges in 1 hole"},
      {"bad/stanford_bunny_open_scan.stl", "boundary edges in 5 holes"},
      {"bad/openscad_nonmanifold_edges.stl", "non-manifold"},
      {"bad/triangle_soup_100.stl", "boundary edges"},
      {"bad/conveyor_zero_area_facets.stl", nullptr},
      {"bad/cube_flipped_facets.stl", nullptr},
      {"bad/self_intersecting_A.stl", nullptr},
  };
  for (const Case& c : cases) {
    const std::string path = models + "/" + c.file;
    const std::string err = errorOf(path);
    if (c.refusal) {
      EXPECT_NE(err.find(c.refusal), std::string::npos) << c.file << ": " << err;
      EXPECT_NE(err.find(c.file), std::string::npos) << "message must name the file: " << err;
    } else {
      EXPECT_EQ(err, "") << c.file;
    }
  }
  const auto zero = validateMesh(readMesh(models + "/bad/conveyor_zero_area_facets.stl"), "c");
  EXPECT_EQ(zero.degenerateTriangles, 34u);
  const auto flipped = validateMesh(readMesh(models + "/bad/cube_flipped_facets.stl"), "f");
  EXPECT_GT(flipped.topology.misorientedEdges, 0u);
  const auto si = validateMesh(readMesh(models + "/bad/self_intersecting_A.stl"), "s");
  // 288: the manifest's 338 less 50 pairs that only touch where an edge of each meets the
  // other's, their common segment shorter than float rounding (1e-6 of an edge).
  std::printf("self_intersecting_A: %zu pairs (MANIFEST: 338)\n", si.selfIntersections);
  EXPECT_GT(si.selfIntersections, 250u);
  EXPECT_LT(si.selfIntersections, 450u);
  // The binary STL whose header starts with "solid" (reader trap).
  const TriangleMesh plate = readMesh(models + "/parts/plate_holes.stl");
  EXPECT_EQ(plate.triangles.size(), 1252u);
  EXPECT_EQ(validateMesh(plate, "plate").topology.boundaryEdges, 0u);
}

}  // namespace
