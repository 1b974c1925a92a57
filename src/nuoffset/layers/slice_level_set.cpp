// Marching squares on one horizontal plane of a level set (OpenVDB core only).
#include "nuoffset/layers/slice_level_set.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <unordered_map>

#include "nuoffset/layers/detail/section_segments.h"

namespace nuoffset {

namespace detail {

namespace {

// Coordinates within +-2^30.
uint64_t edgeKey(int x, int y, int vertical) {
  return (uint64_t(uint32_t(x + (1 << 30))) << 33) | (uint64_t(uint32_t(y + (1 << 30))) << 1) |
         uint64_t(vertical);
}

struct Plane {
  openvdb::FloatGrid::ConstAccessor acc;
  int k0;
  double t;
  double at(int x, int y) const {
    const double a = acc.getValue(openvdb::Coord(x, y, k0));
    return t > 0 ? a + t * (acc.getValue(openvdb::Coord(x, y, k0 + 1)) - a) : a;
  }
};

}  // namespace

void appendSectionSegments(const openvdb::FloatGrid& grid, double zi,
                           const openvdb::CoordBBox* cells, std::vector<SectionSegment>& out,
                           std::vector<SeamCrossing>* seam) {
  const openvdb::math::Transform& xform = grid.transform();
  const int k0 = int(std::floor(zi));
  Plane plane{grid.getConstAccessor(), k0, zi - k0};

  // Footprints (leaf origins in x, y) of the leaves holding either voxel row.
  std::set<std::pair<int, int>> footprints;
  for (auto leaf = grid.tree().cbeginLeaf(); leaf; ++leaf) {
    const openvdb::Coord o = leaf->origin();
    if (cells && !inColumns(*cells, o)) continue;
    if ((k0 >= o.z() && k0 < o.z() + 8) || (k0 + 1 >= o.z() && k0 + 1 < o.z() + 8))
      footprints.insert({o.x(), o.y()});
  }

  // Segments: entry edge -> exit edge, and the crossing point of every edge involved (the
  // first cell to reach an edge places it).
  std::unordered_map<uint64_t, Point2> point;
  const size_t first = out.size();
  auto crossing = [&](uint64_t key, int ax, int ay, double fa, int bx, int by, double fb) {
    if (point.count(key)) return;
    const double s = fa / (fa - fb);
    const openvdb::Vec3d w =
        xform.indexToWorld(openvdb::Vec3d(ax + s * (bx - ax), ay + s * (by - ay), zi));
    point[key] = {w.x(), w.y()};
  };
  for (const auto& [ox, oy] : footprints) {
    for (int x = ox; x < ox + 8; ++x)
      for (int y = oy; y < oy + 8; ++y) {
        // Corners counter-clockwise: c0 (x, y), c1 (x+1, y), c2 (x+1, y+1), c3 (x, y+1).
        const int cx[4] = {x, x + 1, x + 1, x}, cy[4] = {y, y, y + 1, y + 1};
        double f[4];
        int inside = 0;
        for (int i = 0; i < 4; ++i) {
          f[i] = plane.at(cx[i], cy[i]);
          inside |= (f[i] < 0) << i;
        }
        if (inside == 0 || inside == 15) continue;
        // Edge i runs from corner i to corner i+1 (counter-clockwise round the cell).
        const uint64_t keys[4] = {edgeKey(x, y, 0), edgeKey(x + 1, y, 1), edgeKey(x, y + 1, 0),
                                  edgeKey(x, y, 1)};
        int entries[2], exits[2], ne = 0, nx = 0;
        for (int i = 0; i < 4; ++i) {
          const int j = (i + 1) & 3;
          const bool a = f[i] < 0, b = f[j] < 0;
          if (a == b) continue;
          crossing(keys[i], cx[i], cy[i], f[i], cx[j], cy[j], f[j]);
          // Inside before outside (counter-clockwise): the contour enters the cell here.
          if (a)
            entries[ne++] = i;
          else
            exits[nx++] = i;
          // The top and right edges of a tile's last row and column: its neighbours' cells
          // across them come later in the whole grid's order.
          if (seam && ((i == 2 && y == cells->max().y()) || (i == 1 && x == cells->max().x())))
            seam->push_back({keys[i], point[keys[i]]});
        }
        if (ne == 1) {
          out.push_back({keys[entries[0]], keys[exits[0]], {}});
          continue;
        }
        // Saddle: centre inside joins the inside corners, so each entry leaves by the next
        // exit counter-clockwise; centre outside, by the next exit clockwise.
        const bool centreInside = f[0] + f[1] + f[2] + f[3] < 0;
        for (int e = 0; e < 2; ++e) {
          const int from = entries[e];
          int to = -1;
          for (int step = 1; step < 4 && to < 0; ++step) {
            const int cand = centreInside ? (from + step) & 3 : (from - step + 4) & 3;
            if (cand == exits[0] || cand == exits[1]) to = cand;
          }
          out.push_back({keys[from], keys[to], {}});
        }
      }
  }
  for (size_t i = first; i < out.size(); ++i) out[i].at = point.at(out[i].from);
}

std::vector<Contour> linkSectionSegments(std::vector<SectionSegment>& segments,
                                         const std::vector<SeamCrossing>& seam) {
  std::sort(segments.begin(), segments.end(),
            [](const SectionSegment& a, const SectionSegment& b) { return a.from < b.from; });
  std::unordered_map<uint64_t, size_t> index;  // edge key -> the segment starting there
  index.reserve(segments.size());
  for (size_t i = 0; i < segments.size(); ++i) index.emplace(segments[i].from, i);
  for (const SeamCrossing& s : seam) {
    auto it = index.find(s.key);
    if (it != index.end()) segments[it->second].at = s.at;
  }
  // Each loop starts at its smallest key: the first of its segments in sorted order.
  std::vector<char> used(segments.size(), 0);
  std::vector<Contour> out;
  for (size_t s = 0; s < segments.size(); ++s) {
    if (used[s]) continue;
    Contour c;
    size_t i = s;
    while (!used[i]) {
      used[i] = 1;
      c.points.push_back(segments[i].at);
      auto it = index.find(segments[i].to);
      if (it == index.end()) break;  // open at the band's edge (cannot happen for a level set)
      i = it->second;
    }
    if (c.points.size() >= 3) out.push_back(std::move(c));
  }
  return out;
}

}  // namespace detail

std::vector<Contour> sliceLevelSet(const openvdb::FloatGrid& grid, double z) {
  const double zi = grid.transform().worldToIndex(openvdb::Vec3d(0, 0, z)).z();
  std::vector<detail::SectionSegment> segments;
  detail::appendSectionSegments(grid, zi, nullptr, segments);
  return detail::linkSectionSegments(segments);
}

}  // namespace nuoffset
