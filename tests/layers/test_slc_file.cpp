// SLC files: an independent parser written for the test from the format's text, the exact
// toolpath section of a rotated box at the platform corner, agreement with CLI, refusals.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>

#include "helpers/mesh_checks.h"
#include "layers/layer_fixtures.h"
#include "nuoffset/errors.h"
#include "nuoffset/layers/cli_file.h"
#include "nuoffset/layers/slc_file.h"

using namespace nuoffset;
using namespace layer_fixtures;

namespace {

constexpr double kVoxel = 0.004, kLayer = 0.004;  // inches

/// What the test's own parser reads of an SLC file.
struct IndependentSlc {
  std::map<std::string, std::string> keys;  // header keyword -> its text
  size_t headerBytes = 0;
  struct Entry {
    float minZ, thickness, lineWidth, reserved;
  };
  std::vector<Entry> table;
  struct Boundary {
    std::vector<std::pair<float, float>> pts;  // as stored: closed, last == first
    uint32_t gaps;
  };
  struct LayerData {
    float z;
    std::vector<Boundary> boundaries;
  };
  std::vector<LayerData> layers;
  float endZ = 0;
  bool endMark = false;
  size_t trailing = 0;
};

/// From the SLC 2.0 text: header up to CR LF SUB, 256 reserved bytes, a one-byte table size
/// with four floats per entry, then per layer a float z and a uint32 boundary count, per
/// boundary uint32 vertices and gaps and float pairs; a count of 0xFFFFFFFF ends the file.
IndependentSlc parseIndependently(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  const std::string b((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  IndependentSlc r;
  size_t i = 0;
  while (i + 2 < b.size() && !(b[i] == 0x0D && b[i + 1] == 0x0A && b[i + 2] == 0x1A)) ++i;
  r.headerBytes = i;
  std::string header = b.substr(0, i), current;
  std::istringstream words(header);
  std::string w;
  while (words >> w) {
    if (w[0] == '-' && !std::isdigit(static_cast<unsigned char>(w[1]))) {
      current = w;
      r.keys[current] = "";
    } else if (!current.empty()) {
      r.keys[current] += (r.keys[current].empty() ? "" : " ") + w;
    }
  }
  size_t pos = i + 3 + 256;
  auto f32 = [&] {
    float v;
    std::memcpy(&v, b.data() + pos, 4);
    pos += 4;
    return v;
  };
  auto u32 = [&] {
    uint32_t v;
    std::memcpy(&v, b.data() + pos, 4);
    pos += 4;
    return v;
  };
  const int entries = static_cast<unsigned char>(b[pos++]);
  for (int e = 0; e < entries; ++e) {
    IndependentSlc::Entry x;
    x.minZ = f32(), x.thickness = f32(), x.lineWidth = f32(), x.reserved = f32();
    r.table.push_back(x);
  }
  while (pos + 8 <= b.size()) {
    const float z = f32();
    const uint32_t n = u32();
    if (n == 0xFFFFFFFFu) {
      r.endZ = z, r.endMark = true;
      break;
    }
    IndependentSlc::LayerData L{z, {}};
    for (uint32_t k = 0; k < n; ++k) {
      IndependentSlc::Boundary bd;
      const uint32_t v = u32();
      bd.gaps = u32();
      for (uint32_t q = 0; q < v; ++q) {
        const float x = f32();
        bd.pts.push_back({x, f32()});
      }
      L.boundaries.push_back(bd);
    }
    r.layers.push_back(L);
  }
  r.trailing = b.size() - pos;
  return r;
}

double shoelace(const std::vector<std::pair<float, float>>& p) {
  double a = 0;
  for (size_t i = 0; i + 1 < p.size(); ++i)
    a += double(p[i].first) * p[i + 1].second - double(p[i + 1].first) * p[i].second;
  return 0.5 * a;
}

}  // namespace

TEST(SlcFile, RotatedCornerBoxReadIndependentlyMatchesTheExactSectionAndTheCliFile) {
  const std::string d = checks::scratchDir("slc_box");
  const oracle::Box b = cornerBox();
  const CompensateResult r =
      compensateForSlicing(makeBox(b.centre, b.size, b.rotateDegrees), kVoxel);
  SliceOptions o;
  o.layerThickness = kLayer;
  SlcWriter slc(d + "/box.slc", Unit::Inch, kLayer);
  CliWriter cliAscii(d + "/box.cli", CliHeader{25.4, {{1, "box"}}, false});
  CliWriter cliBinary(d + "/box_bin.cli", CliHeader{25.4, {{1, "box"}}, true});
  LayerFanOut all;
  all.attach(&slc), all.attach(&cliAscii), all.attach(&cliBinary);
  const SliceStats stats = sliceLayers(*r.toolpathField, o, all);
  EXPECT_FALSE(std::filesystem::exists(d + "/box.slc")) << "nothing in place before finish()";
  all.finish();
  ASSERT_GT(stats.layers, 50u);

  const IndependentSlc s = parseIndependently(d + "/box.slc");
  EXPECT_LE(s.headerBytes, 2048u);
  EXPECT_EQ(s.keys.at("-SLCVER"), "2.0");
  EXPECT_EQ(s.keys.at("-UNIT"), "INCH");
  EXPECT_EQ(s.keys.at("-TYPE"), "PART");
  ASSERT_TRUE(s.keys.count("-PACKAGE"));
  ASSERT_TRUE(s.keys.count("-EXTENTS"));
  ASSERT_EQ(s.table.size(), 1u);
  EXPECT_EQ(s.table[0].lineWidth, 0.0f) << "contours are compensated already";
  EXPECT_FLOAT_EQ(s.table[0].thickness, float(kLayer));
  ASSERT_EQ(s.layers.size(), stats.layers);
  EXPECT_FLOAT_EQ(s.table[0].minZ, s.layers.front().z);
  EXPECT_TRUE(s.endMark);
  EXPECT_EQ(s.endZ, s.layers.back().z);
  EXPECT_EQ(s.trailing, 0u);

  // Extents: the box of every vertex and layer.
  float lo[3] = {HUGE_VALF, HUGE_VALF, HUGE_VALF}, hi[3] = {-HUGE_VALF, -HUGE_VALF, -HUGE_VALF};
  const oracle::Machine m = oracle::viperPro();
  double worst = 0;
  size_t onFaces = 0;
  for (size_t i = 0; i < s.layers.size(); ++i) {
    const auto& L = s.layers[i];
    if (i) {
      EXPECT_GT(L.z, s.layers[i - 1].z);
    }
    ASSERT_EQ(L.boundaries.size(), 1u) << "z " << L.z;
    for (const auto& bd : L.boundaries) {
      ASSERT_GE(bd.pts.size(), 4u);
      EXPECT_EQ(bd.pts.front(), bd.pts.back()) << "boundaries are closed";
      EXPECT_EQ(bd.gaps, 0u);
      EXPECT_GT(shoelace(bd.pts), 0) << "exterior boundaries are counter-clockwise";
      for (const auto& [x, y] : bd.pts) {
        lo[0] = std::min(lo[0], x), hi[0] = std::max(hi[0], x);
        lo[1] = std::min(lo[1], y), hi[1] = std::max(hi[1], y);
        // On faces (clear of the corners by 2 voxels): within 0.1 voxel of the exact section.
        auto f = oracle::boxToolpathFaces(m, b, {double(x), double(y), double(L.z)});
        std::array<double, 4> walls{f[0], f[1], f[2], f[3]};
        std::sort(walls.begin(), walls.end());
        if (walls[2] > -2 * kVoxel) continue;
        if (f[4] > -2 * kVoxel || f[5] > -2 * kVoxel) continue;  // near the top or bottom
        worst = std::max(worst, std::fabs(walls[3]) / kVoxel);
        ++onFaces;
      }
    }
    lo[2] = std::min(lo[2], L.z), hi[2] = std::max(hi[2], L.z);
  }
  std::printf("SLC of the rotated corner box: %zu layers, %zu face points, worst %.4f voxel\n",
              s.layers.size(), onFaces, worst);
  EXPECT_GT(onFaces, 200u);  // simplification keeps few points on the flat faces
  EXPECT_LE(worst, 0.1);
  std::ostringstream ext;
  ext.precision(9);
  ext << lo[0] << "," << hi[0] << " " << lo[1] << "," << hi[1] << " " << lo[2] << "," << hi[2];
  EXPECT_EQ(s.keys.at("-EXTENTS"), ext.str());

  // CLI and SLC of the same run agree to float precision: bit for bit with binary CLI
  // (float32 both), within 9 significant digits with ASCII CLI.
  const LayerFile bin = readCliFile(d + "/box_bin.cli"), asc = readCliFile(d + "/box.cli");
  ASSERT_EQ(bin.layers.size(), s.layers.size());
  ASSERT_EQ(asc.layers.size(), s.layers.size());
  for (size_t i = 0; i < s.layers.size(); ++i) {
    const auto& pts = s.layers[i].boundaries[0].pts;
    const auto& cb = bin.layers[i].contours.at(0).points;
    const auto& ca = asc.layers[i].contours.at(0).points;
    ASSERT_EQ(cb.size() + 1, pts.size());
    ASSERT_EQ(ca.size() + 1, pts.size());
    EXPECT_EQ(float(bin.layers[i].z), s.layers[i].z);
    for (size_t k = 0; k + 1 < pts.size(); ++k) {
      EXPECT_EQ(float(cb[k].x), pts[k].first);
      EXPECT_EQ(float(cb[k].y), pts[k].second);
      EXPECT_NEAR(ca[k].x, pts[k].first, 2e-6 * std::fabs(ca[k].x));
      EXPECT_NEAR(ca[k].y, pts[k].second, 2e-6 * std::fabs(ca[k].y));
    }
  }

  // The product's reader gives the same.
  const SlcFile back = readSlcFile(d + "/box.slc");
  EXPECT_EQ(back.unit, Unit::Inch);
  ASSERT_EQ(back.layers.size(), s.layers.size());
  EXPECT_EQ(back.sampling.at(0).lineWidthCompensation, 0);
  for (size_t i = 0; i < s.layers.size(); ++i)
    EXPECT_EQ(back.layers[i].contours.at(0).points.size() + 1,
              s.layers[i].boundaries[0].pts.size());
}

TEST(SlcFile, HolesAreClockwiseAndTheUnitIsMillimetres) {
  const std::string d = checks::scratchDir("slc_frame");
  const CompensateResult r =
      compensateForSlicing(makeFrame({12, 9, 0.2}, {1.0, 0.8, 0.4}, 0.4), kVoxel);
  SliceOptions o;
  o.layerThickness = kLayer;
  SlcWriter slc(d + "/frame.slc", Unit::Millimetre, kLayer * 25.4);
  ScaledLayerSink mm(slc, 25.4);
  sliceLayers(*r.toolpathField, o, mm);
  mm.finish();
  const IndependentSlc s = parseIndependently(d + "/frame.slc");
  EXPECT_EQ(s.keys.at("-UNIT"), "MM");
  ASSERT_FALSE(s.layers.empty());
  for (const auto& L : s.layers) {
    ASSERT_EQ(L.boundaries.size(), 2u);
    int ccw = 0, cw = 0;
    for (const auto& bd : L.boundaries) (shoelace(bd.pts) > 0 ? ccw : cw)++;
    EXPECT_EQ(ccw, 1);
    EXPECT_EQ(cw, 1) << "interior boundaries are clockwise";
    EXPECT_GT(L.boundaries[0].pts[0].first, 11 * 25.4);  // millimetres
  }
}

TEST(SlcFile, MalformedFilesAreRefusedWithTheFileAndByteOffsetNamed) {
  const std::string d = checks::scratchDir("slc_bad");
  SlcWriter w(d + "/good.slc", Unit::Inch, 0.004);
  Layer L;
  L.z = 0.004;
  L.contours.push_back(Contour{{{0, 0}, {1, 0}, {1, 1}, {0, 1}}, 1});
  w.add(L);
  L.z = 0.008;
  w.add(L);
  w.finish();
  std::ifstream in(d + "/good.slc", std::ios::binary);
  const std::string good((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(parseSlc(good, "good.slc").layers.size(), 2u);
  auto refusal = [&](const std::string& bytes) -> std::string {
    try {
      parseSlc(bytes, "x.slc");
    } catch (const BadInput& e) {
      return e.what();
    }
    return "";
  };
  // Every truncation is refused, naming the file and a byte offset.
  for (size_t cut = 0; cut < good.size(); cut += 7) {
    const std::string m = refusal(good.substr(0, cut));
    ASSERT_FALSE(m.empty()) << "truncated at " << cut << " was accepted";
    EXPECT_NE(m.find("x.slc"), std::string::npos) << m;
    EXPECT_NE(m.find("at byte"), std::string::npos) << m;
  }
  const size_t header = good.find("\r\n\x1a");
  std::string noVersion = good;
  noVersion.replace(0, 7, "-XLCVER");
  EXPECT_NE(refusal(noVersion).find("no -SLCVER"), std::string::npos);
  std::string badUnit = good;
  badUnit.replace(badUnit.find("INCH"), 4, "FEET");
  EXPECT_NE(refusal(badUnit).find("-UNIT"), std::string::npos);
  // A boundary whose last vertex is not its first.
  std::string open = good;
  const size_t firstX = header + 3 + 256 + 1 + 16 + 4 + 4 + 8;
  float x = 0.5f;
  std::memcpy(open.data() + firstX, &x, 4);
  EXPECT_NE(refusal(open).find("not closed"), std::string::npos) << refusal(open);
  // A boundary count far beyond the file.
  std::string huge = good;
  const uint32_t n = 100000000;
  std::memcpy(huge.data() + header + 3 + 256 + 1 + 16 + 4, &n, 4);
  EXPECT_NE(refusal(huge).find("beyond the file"), std::string::npos);
  EXPECT_NE(refusal(good + "x").find("after the end mark"), std::string::npos);
  EXPECT_THROW(readSlcFile(d + "/missing.slc"), BadInput);
}
