// Laser layers against the exact toolpath cross-section (DESIGN section 3), orientation and
// holes, and CLI round trips checked by an independent parser.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

#include "helpers/layer_checks.h"
#include "helpers/mesh_checks.h"
#include "helpers/oracle.h"
#include "layers/layer_fixtures.h"
#include "nuoffset/errors.h"
#include "nuoffset/layers/cli_file.h"
#include "nuoffset/layers/slice_layers.h"
#include "nuoffset/layers/slice_level_set.h"
#include "nuoffset/machine/machine_profile.h"
#include "nuoffset/machine/place_on_platform.h"
#include "nuoffset/mesh/primitives.h"
#include "nuoffset/mesh/read_mesh.h"
#include "nuoffset/pipeline/compensate.h"

using namespace nuoffset;

namespace {

constexpr double kVoxel = 0.004, kLayer = 0.004;  // inches

using layer_fixtures::viperPro;

CompensateResult compensateForSlicing(const TriangleMesh& part, double voxel = kVoxel) {
  return layer_fixtures::compensateForSlicing(part, voxel);
}

std::vector<Layer> slice(const openvdb::FloatGrid& g, int part = 1) {
  SliceOptions o;
  o.layerThickness = kLayer;
  o.part = part;
  return sliceLayers(g, o);
}

/// Area of the exact cross-section of the box's toolpath at height z: the region where
/// every face term n_i.v - d_i + sigma_v(n_i) <= 0, star-shaped about the box centre,
/// traced by bisection along 4096 rays.
double exactSectionArea(const oracle::Box& b, double z) {
  const oracle::Machine m = oracle::viperPro();
  const int rays = 4096;
  std::vector<Point2> poly;
  for (int i = 0; i < rays; ++i) {
    const double a = 2 * M_PI * i / rays;
    double lo = 0, hi = std::max(b.size.x, b.size.y);
    for (int it = 0; it < 60; ++it) {
      const double r = 0.5 * (lo + hi);
      const Vec3 v{b.centre.x + r * std::cos(a), b.centre.y + r * std::sin(a), z};
      (oracle::boxToolpath(m, b, v) < 0 ? lo : hi) = r;
    }
    poly.push_back({b.centre.x + lo * std::cos(a), b.centre.y + lo * std::sin(a)});
  }
  return signedArea(Contour{poly, 1});
}

struct SliceCase {
  const char* name;
  oracle::Box box;
};
class LayerOracle : public ::testing::TestWithParam<SliceCase> {};

TEST_P(LayerOracle, AreasAndVerticesMatchExactCrossSection) {
  const oracle::Box& b = GetParam().box;
  const CompensateResult r = compensateForSlicing(makeBox(b.centre, b.size, b.rotateDegrees));
  const std::vector<Layer> layers = slice(*r.toolpathField);
  const oracle::Machine m = oracle::viperPro();
  // Layers: every plane k T inside the toolpath (bottom raised by the cure depth, top kept).
  const double bottom =
      b.centre.z - 0.5 * b.size.z + oracle::support(m, {b.centre.x, b.centre.y, 0}, {0, 0, -1});
  ASSERT_FALSE(layers.empty());
  EXPECT_NEAR(layers.front().z, std::ceil(bottom / kLayer + 0.01) * kLayer, 1.01 * kLayer);
  EXPECT_NEAR(layers.back().z, b.centre.z + 0.5 * b.size.z, 1e-9);
  double worstArea = 0, worstVertex = 0;
  size_t checked = 0;
  for (const Layer& L : layers) {
    ASSERT_EQ(L.contours.size(), 1u) << "z " << L.z;
    const Contour& c = L.contours[0];
    EXPECT_GT(signedArea(c), 0) << "outer contours are counter-clockwise";
    EXPECT_FALSE(selfIntersects(c));
    for (size_t i = 0; i < c.points.size(); ++i) {
      const Point2 &p = c.points[i], &q = c.points[(i + 1) % c.points.size()];
      ASSERT_GT(std::hypot(p.x - q.x, p.y - q.y), 1e-12) << "zero-length segment";
    }
    if (L.z < bottom + 3 * kVoxel || L.z > b.centre.z + 0.5 * b.size.z - kVoxel) continue;
    const double exact = exactSectionArea(b, L.z);
    worstArea = std::max(worstArea, std::fabs(signedArea(c) - exact) / exact);
    // Vertices of the raw marching-squares loop (simplification keeps only corners here).
    const std::vector<Contour> raw = sliceLevelSet(*r.toolpathField, L.z);
    ASSERT_EQ(raw.size(), 1u);
    for (const Point2& p : raw[0].points) {
      auto f = oracle::boxToolpathFaces(m, b, {p.x, p.y, L.z});
      std::array<double, 4> walls{f[0], f[1], f[2], f[3]};
      std::sort(walls.begin(), walls.end());
      if (walls[2] > -2 * kVoxel) continue;  // within 2 voxels of a corner
      worstVertex = std::max(worstVertex, std::fabs(walls[3]) / kVoxel);
      ++checked;
    }
  }
  std::printf("[%s] %zu layers, worst area error %.5f%%, worst vertex %.4f voxel (%zu)\n",
              GetParam().name, layers.size(), 100 * worstArea, worstVertex, checked);
  EXPECT_LE(worstArea, 1e-3);
  EXPECT_LE(worstVertex, 0.1);
  EXPECT_GT(checked, 1000u);
}

INSTANTIATE_TEST_SUITE_P(
    ViperProCorner, LayerOracle,
    ::testing::Values(SliceCase{"box", {{14.5, 12.0, 0.25}, {0.6, 0.6, 0.5}, 0}},
                      SliceCase{"rotated", {{14.3, 11.8, 0.25}, {0.6, 0.6, 0.5}, 25}}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(Layers, FrameHoleIsClockwiseInsideItsOuterContour) {
  const CompensateResult r =
      compensateForSlicing(makeFrame({12, 9, 0.2}, {1.0, 0.8, 0.4}, 0.4), 0.003);
  const std::vector<Layer> layers = slice(*r.toolpathField);
  ASSERT_GT(layers.size(), 80u);
  for (const Layer& L : layers) {
    ASSERT_EQ(L.contours.size(), 2u) << "z " << L.z;
    const Contour* outer = &L.contours[0];
    const Contour* hole = &L.contours[1];
    if (signedArea(*outer) < 0) std::swap(outer, hole);
    EXPECT_GT(signedArea(*outer), 0);
    EXPECT_LT(signedArea(*hole), 0);
    EXPECT_TRUE(contains(*outer, hole->points[0]));
  }
  // Above the part nothing: no layer beyond its top.
  EXPECT_LE(layers.back().z, 0.4 + 1e-9);
}

/// Loops of the plane z through a closed mesh, straight from its triangles (an oracle
/// independent of the level set): segments linked through shared mesh edges, oriented by
/// the triangles' outward normals (inside on the left). Returns the loops' signed areas.
std::vector<double> meshSectionLoops(const TriangleMesh& mesh, double z) {
  std::map<std::pair<uint32_t, uint32_t>, Point2> at;  // crossing point of each mesh edge
  std::map<std::pair<uint32_t, uint32_t>, std::pair<uint32_t, uint32_t>> next;
  auto cut = [&](uint32_t a, uint32_t b) {
    const auto key = std::minmax(a, b);
    const Vec3 &p = mesh.vertices[key.first], &q = mesh.vertices[key.second];
    const double t = (z - p.z) / (q.z - p.z);
    at[{key.first, key.second}] = {p.x + t * (q.x - p.x), p.y + t * (q.y - p.y)};
    return std::pair<uint32_t, uint32_t>(key.first, key.second);
  };
  for (const auto& t : mesh.triangles) {
    std::vector<std::pair<uint32_t, uint32_t>> crossings;
    for (int e = 0; e < 3; ++e) {
      const uint32_t a = t[e], b = t[(e + 1) % 3];
      const bool ba = mesh.vertices[a].z < z, bb = mesh.vertices[b].z < z;
      if (ba != bb) crossings.push_back(cut(a, b));
    }
    if (crossings.size() != 2) continue;
    const Vec3 n =
        cross(mesh.vertices[t[1]] - mesh.vertices[t[0]], mesh.vertices[t[2]] - mesh.vertices[t[0]]);
    const Point2 p = at[crossings[0]], q = at[crossings[1]];
    // Direction with the inside (against n) on the left: d = (-n_y, n_x).
    const double along = (q.x - p.x) * -n.y + (q.y - p.y) * n.x;
    if (along >= 0)
      next[crossings[0]] = crossings[1];
    else
      next[crossings[1]] = crossings[0];
  }
  std::vector<double> areas;
  std::map<std::pair<uint32_t, uint32_t>, bool> used;
  for (const auto& [start, unused] : next) {
    if (used[start]) continue;
    Contour c;
    auto k = start;
    while (!used[k] && next.count(k)) {
      used[k] = true;
      c.points.push_back(at[k]);
      k = next[k];
    }
    if (c.points.size() >= 3) areas.push_back(signedArea(c));
  }
  return areas;
}

TEST(Layers, PlateHolesEveryHoleClockwiseInsideItsOuter) {
  const std::string models = checks::sharedModels();
  if (models.empty()) GTEST_SKIP() << "../shared/models is absent; plate_holes.stl not tested";
  const std::string path = models + "/parts/plate_holes.stl";
  TriangleMesh mm = readMesh(path);
  Placement pl;
  pl.at = std::array<double, 2>{0, 0};  // 8 x 12 x 0.5 in: the platform centre
  const TriangleMesh part = placeOnPlatform(mm, Unit::Millimetre, pl, viperPro(), path);
  const CompensateResult r = compensateForSlicing(part, 0.01);  // coarse: topology only
  const Box3 b = part.bounds();
  SliceOptions o;
  o.layerThickness = 0.02;
  const std::vector<Layer> layers = sliceLayers(*r.toolpathField, o);
  ASSERT_FALSE(layers.empty());
  size_t checkedLayers = 0;
  for (const Layer& L : layers) {
    if (L.z < b.min.z + 0.02 || L.z > b.max.z - 0.02) continue;  // clear of the plate faces
    const std::vector<double> loops = meshSectionLoops(part, L.z);
    const size_t holes =
        size_t(std::count_if(loops.begin(), loops.end(), [](double a) { return a < 0; }));
    size_t cw = 0;
    for (const Contour& c : L.contours) {
      if (signedArea(c) >= 0) continue;
      ++cw;
      bool inside = false;
      for (const Contour& outer : L.contours)
        if (signedArea(outer) > 0 && contains(outer, c.points[0])) inside = true;
      EXPECT_TRUE(inside) << "hole at z " << L.z << " is not inside an outer contour";
    }
    EXPECT_EQ(cw, holes) << "z " << L.z;
    EXPECT_GT(holes, 0u);
    ++checkedLayers;
  }
  std::printf("plate_holes: %zu layers checked\n", checkedLayers);
  EXPECT_GT(checkedLayers, 0u);
}

// ---- CLI files ----

/// An ASCII CLI parser written for the test from the format's text, separate from the
/// project's reader: layer heights and point counts per polyline.
struct Parsed {
  double units = 0;
  std::vector<double> z;
  std::vector<std::vector<int>> counts;  // per layer, per polyline: n
  long layersDeclared = -1;
};
Parsed parseAsciiIndependently(const std::string& path) {
  std::ifstream in(path);
  Parsed p;
  std::string line;
  while (std::getline(in, line)) {
    if (line.compare(0, 8, "$$UNITS/") == 0) p.units = std::atof(line.c_str() + 8);
    if (line.compare(0, 9, "$$LAYERS/") == 0) p.layersDeclared = std::atol(line.c_str() + 9);
    if (line.compare(0, 8, "$$LAYER/") == 0) {
      p.z.push_back(std::atof(line.c_str() + 8));
      p.counts.emplace_back();
    }
    if (line.compare(0, 11, "$$POLYLINE/") == 0) {
      int id, dir, n;
      std::sscanf(line.c_str() + 11, "%d,%d,%d", &id, &dir, &n);
      p.counts.back().push_back(n);
    }
  }
  return p;
}
/// The same from the binary geometry: commands 127 (layer) and 130 (polyline).
Parsed parseBinaryIndependently(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string b((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  Parsed p;
  const size_t h = b.find("$$HEADEREND");
  const size_t u = b.find("$$UNITS/");
  p.units = std::atof(b.c_str() + u + 8);
  p.layersDeclared = std::atol(b.c_str() + b.find("$$LAYERS/") + 9);
  for (size_t pos = h + 11; pos + 2 <= b.size();) {
    uint16_t cmd;
    std::memcpy(&cmd, &b[pos], 2);
    pos += 2;
    if (cmd == 127) {
      float z;
      std::memcpy(&z, &b[pos], 4);
      pos += 4;
      p.z.push_back(z);
      p.counts.emplace_back();
    } else if (cmd == 130) {
      int32_t v[3];
      std::memcpy(v, &b[pos], 12);
      pos += 12 + size_t(v[2]) * 8;
      p.counts.back().push_back(v[2]);
    } else {
      ADD_FAILURE() << "unexpected command " << cmd;
      break;
    }
  }
  return p;
}

TEST(CliFile, AsciiAndBinaryRoundTripAndAgreeWithAnIndependentParser) {
  const std::string d = checks::scratchDir("cli_file");
  const CompensateResult r =
      compensateForSlicing(makeFrame({12, 9, 0.2}, {1.0, 0.8, 0.4}, 0.4), 0.003);
  LayerFile f;
  f.unitsMm = 25.4;
  f.labels = {{1, "frame"}};
  f.layers = slice(*r.toolpathField);
  for (bool binary : {false, true}) {
    f.binary = binary;
    const std::string path = d + (binary ? "/frame_bin.cli" : "/frame.cli");
    writeCliFile(path, f);
    const LayerFile back = readCliFile(path);
    EXPECT_EQ(back.binary, binary);
    EXPECT_DOUBLE_EQ(back.unitsMm, 25.4);
    ASSERT_EQ(back.labels.size(), 1u);
    EXPECT_EQ(back.labels[0].second, "frame");
    ASSERT_EQ(back.layers.size(), f.layers.size());
    const double tol = binary ? 2e-6 : 1e-8;  // float32 in binary, 9 digits in ASCII
    for (size_t i = 0; i < f.layers.size(); ++i) {
      EXPECT_NEAR(back.layers[i].z, f.layers[i].z, tol * 10);
      ASSERT_EQ(back.layers[i].contours.size(), f.layers[i].contours.size());
      for (size_t c = 0; c < f.layers[i].contours.size(); ++c) {
        const auto &a = f.layers[i].contours[c].points, &bp = back.layers[i].contours[c].points;
        ASSERT_EQ(a.size(), bp.size());
        for (size_t k = 0; k < a.size(); ++k) {
          EXPECT_NEAR(a[k].x, bp[k].x, tol * 20);
          EXPECT_NEAR(a[k].y, bp[k].y, tol * 20);
        }
        EXPECT_EQ(signedArea(f.layers[i].contours[c]) > 0,
                  signedArea(back.layers[i].contours[c]) > 0);
      }
    }
    const Parsed p = binary ? parseBinaryIndependently(path) : parseAsciiIndependently(path);
    EXPECT_DOUBLE_EQ(p.units, 25.4);
    EXPECT_EQ(p.layersDeclared, long(f.layers.size()));
    ASSERT_EQ(p.z.size(), f.layers.size());
    for (size_t i = 0; i < p.z.size(); ++i) {
      EXPECT_NEAR(p.z[i], f.layers[i].z, 1e-6);
      ASSERT_EQ(p.counts[i].size(), f.layers[i].contours.size());
      for (size_t c = 0; c < p.counts[i].size(); ++c)  // closed: first point repeated
        EXPECT_EQ(size_t(p.counts[i][c]), f.layers[i].contours[c].points.size() + 1);
    }
  }
}

TEST(CliFile, MalformedFilesAreRefusedWithTheFileNamed) {
  const std::string d = checks::scratchDir("cli_file_bad");
  const std::string good =
      "$$HEADERSTART\n$$ASCII\n$$UNITS/1\n$$VERSION/200\n$$LAYERS/1\n$$HEADEREND\n"
      "$$GEOMETRYSTART\n$$LAYER/0.1\n$$POLYLINE/1,1,4,0,0,1,0,1,1,0,0\n$$GEOMETRYEND\n";
  EXPECT_EQ(parseCli(good, "good").layers.size(), 1u);
  static const char kHugeCount[] =
      "$$HEADERSTART\n$$BINARY\n$$UNITS/1\n$$HEADEREND\x82\x00\x01\x00\x00\x00\x01\x00\x00\x00"
      "\xff\xff\xff\x7f";
  const std::pair<std::string, std::string> cases[] = {
      {"", "no $$HEADERSTART"},
      {"$$HEADERSTART\n$$ASCII\n$$UNITS/1\n", "no $$HEADEREND"},
      {"$$HEADERSTART\n$$UNITS/1\n$$HEADEREND\n", "$$ASCII or $$BINARY"},
      {good.substr(0, good.size() - 15), "$$GEOMETRYEND"},
      {"$$HEADERSTART\n$$ASCII\n$$UNITS/1\n$$HEADEREND\n$$LAYER/0.1\n$$POLYLINE/1,1,9,0,0\n"
       "$$GEOMETRYEND\n",
       "point count"},
      {"$$HEADERSTART\n$$ASCII\n$$UNITS/1\n$$LAYERS/3\n$$HEADEREND\n$$LAYER/x\n$$GEOMETRYEND\n",
       "bad number"},
      {"$$HEADERSTART\n$$BINARY\n$$UNITS/1\n$$HEADEREND\x7f", "truncated"},
      {std::string(kHugeCount, sizeof kHugeCount - 1), "point count beyond the file"},
  };
  for (const auto& [text, needle] : cases) {
    try {
      parseCli(text, "case.cli");
      ADD_FAILURE() << "accepted: " << needle;
    } catch (const BadInput& e) {
      EXPECT_NE(std::string(e.what()).find("case.cli"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos)
          << e.what() << " (wanted: " << needle << ")";
    }
  }
}

}  // namespace

TEST(TiledSlicer, AGridCutIntoTilesGivesTheWholeGridsLayersBitForBit) {
  // The plate with holes' toolpath, given whole as every tile's grid but cut by cell boxes
  // of 24 voxels (3 leaves): seams cross every hole and the outer walls, and the tiles'
  // pieces, linked at the end, must be sliceLayers' layers, fill and reference included.
  const TriangleMesh part = makePlateWithHoles({-13.0, -10.5, 0.1}, {1.2, 0.9, 0.2}, 3, 2, 0.12, 8);
  const CompensateResult r = compensateForSlicing(part);
  ASSERT_TRUE(r.toolpathField && r.part);
  SliceOptions o;
  o.layerThickness = kLayer;
  o.part = 3;
  HatchOptions h;
  h.spacing = 0.02;
  o.hatch = h;
  o.reference = r.part.get();
  // Every crossing kept (no simplification), so that each seam point counts: a crossing
  // interpolated from the other end of its edge can differ in the last bit.
  o.simplifyTolerance = 1e-300;
  const std::vector<Layer> whole = sliceLayers(*r.toolpathField, o);
  ASSERT_GT(whole.size(), 40u);
  // Tiles over both grids' leaves (the part's band reaches farther out).
  openvdb::CoordBBox box = r.toolpathField->evalActiveVoxelBoundingBox();
  box.expand(r.part->evalActiveVoxelBoundingBox());
  box.expand(8);
  const int side = 24;
  const int x0 = box.min().x() & ~7, y0 = box.min().y() & ~7;
  TiledSlicer slicer(o);
  size_t tiles = 0;
  for (int y = y0; y <= box.max().y(); y += side)
    for (int x = x0; x <= box.max().x(); x += side) {
      slicer.addTile(*r.toolpathField,
                     openvdb::CoordBBox(openvdb::Coord(x, y, box.min().z()),
                                        openvdb::Coord(x + side - 1, y + side - 1, box.max().z())),
                     r.part.get());
      ++tiles;
    }
  EXPECT_GT(slicer.heldBytes(), 0u);
  LayerCollector tiled;
  const SliceStats stats = slicer.finish(tiled);
  EXPECT_EQ(stats.layers, whole.size());
  EXPECT_EQ(checks::firstLayerDifference(whole, tiled.layers), "");
  std::printf("%zu tiles of %d voxels: %zu layers equal to the whole grid's; %zu bytes of pieces\n",
              tiles, side, whole.size(), slicer.heldBytes());
}
