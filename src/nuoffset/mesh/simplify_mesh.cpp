// simplifyMesh: half-edge collapses in passes over the vertices, each collapse checked for
// error (cheapest first: the kept vertex's quadric; the removed vertex's distance to its new
// fan and each new triangle's covered-surface quadric), shape (no turned or degenerate
// triangle, a valence cap) and topology (one closed fan, the link condition).
#include "nuoffset/mesh/simplify_mesh.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

namespace nuoffset {
namespace {

constexpr uint32_t kNone = UINT32_MAX;

double quality(const Vec3& a, const Vec3& b, const Vec3& c) {
  const double l2 = std::max({dot(b - a, b - a), dot(c - b, c - b), dot(a - c, a - c)});
  return l2 > 0 ? length(cross(b - a, c - a)) / l2 : 0;
}

/// The area-weighted sum of squared distances to a set of planes (Garland and Heckbert's
/// quadric), with the weights' sum, so that rmsDistance(p) is p's root-mean-square distance
/// to the planes over the area of the triangles that had them. (Area weighting keeps the
/// normals of small triangles, which rounding tilts most, from dominating it.)
struct Quadric {
  double xx = 0, xy = 0, xz = 0, xw = 0, yy = 0, yz = 0, yw = 0, zz = 0, zw = 0, ww = 0;
  double area = 0;

  /// The plane of triangle (a, b, c), weighted by its area.
  static Quadric ofTriangle(const Vec3& a, const Vec3& b, const Vec3& c) {
    const Vec3 m = cross(b - a, c - a);
    const double twice = length(m);
    if (twice == 0) return {};
    const Vec3 n = m / twice;
    const double w = -dot(n, a), s = twice / 2;
    return {s * n.x * n.x,
            s * n.x * n.y,
            s * n.x * n.z,
            s * n.x * w,
            s * n.y * n.y,
            s * n.y * n.z,
            s * n.y * w,
            s * n.z * n.z,
            s * n.z * w,
            s * w * w,
            s};
  }
  Quadric& operator+=(const Quadric& q) {
    xx += q.xx, xy += q.xy, xz += q.xz, xw += q.xw, yy += q.yy;
    yz += q.yz, yw += q.yw, zz += q.zz, zw += q.zw, ww += q.ww, area += q.area;
    return *this;
  }
  /// The mean distance (root mean square, mesh units) of @a p to the planes.
  double rmsDistance(const Vec3& p) const {
    if (area <= 0) return 0;
    const double x = p.x, y = p.y, z = p.z;
    const double e = x * (xx * x + 2 * (xy * y + xz * z + xw)) + y * (yy * y + 2 * (yz * z + yw)) +
                     z * (zz * z + 2 * zw) + ww;
    return std::sqrt(std::max(0.0, e / area));
  }
};

/// One triangle of a vertex's fan, rotated so that the vertex comes first: (v, a, b).
struct FanCorner {
  uint32_t triangle, a, b;
};

class Simplifier {
 public:
  Simplifier(const TriangleMesh& mesh, const std::vector<float>& error,
             const SimplifyOptions& options)
      : o_(options),
        points_(mesh.vertices),
        triangles_(mesh.triangles),
        error_(triangles_.size(), 0.0),
        alive_(triangles_.size(), 1),
        around_(points_.size()),
        quadric_(points_.size()),
        cover_(triangles_.size()) {
    for (size_t t = 0; t < triangles_.size(); ++t) {
      if (!error.empty()) error_[t] = error[t];
      const auto& tri = triangles_[t];
      const Quadric q = Quadric::ofTriangle(points_[tri[0]], points_[tri[1]], points_[tri[2]]);
      for (uint32_t v : tri) around_[v].push_back(uint32_t(t)), quadric_[v] += q;
      cover_[t] = q;
    }
  }

  /// Passes over the dirty vertices (all, at first) until one removes none.
  void run(SimplifyStats& stats) {
    std::vector<uint8_t> dirty(points_.size(), 1), next(points_.size(), 0);
    for (stats.passes = 0; stats.passes < o_.maxPasses;) {
      ++stats.passes;
      size_t removed = 0;
      for (uint32_t u = 0; u < points_.size(); ++u)
        if (dirty[u] && collapseVertex(u, next)) ++removed;
      stats.collapses += removed;
      if (!removed) break;
      dirty.swap(next);
      std::fill(next.begin(), next.end(), 0);
    }
  }

  TriangleMesh result(std::vector<uint32_t>* source) const {
    TriangleMesh out;
    std::vector<uint32_t> index(points_.size(), kNone);
    if (source) source->clear();
    for (uint32_t v = 0; v < points_.size(); ++v)
      if (!around_[v].empty()) {
        index[v] = uint32_t(out.vertices.size());
        out.vertices.push_back(points_[v]);
        if (source) source->push_back(v);
      }
    for (size_t t = 0; t < triangles_.size(); ++t)
      if (alive_[t]) {
        const auto& tri = triangles_[t];
        out.triangles.push_back({index[tri[0]], index[tri[1]], index[tri[2]]});
      }
    return out;
  }

 private:
  /// The fan of @a v, or false if its triangles do not form one fan of two-triangle edges:
  /// closed (a cycle, every neighbour once as a and once as b) or, with @a allowOpen, open
  /// (a chain: v on a boundary).
  bool fanOf(uint32_t v, std::vector<FanCorner>& fan, bool allowOpen) const {
    fan.clear();
    for (uint32_t t : around_[v]) {
      const auto& tri = triangles_[t];
      const int k = tri[0] == v ? 0 : (tri[1] == v ? 1 : 2);
      fan.push_back({t, tri[(k + 1) % 3], tri[(k + 2) % 3]});
    }
    if (fan.size() < 2) return false;
    size_t starts = 0;
    for (const FanCorner& c : fan) {
      size_t asA = 0, asB = 0, bAsB = 0;
      for (const FanCorner& d : fan) asA += d.a == c.a, asB += d.b == c.a, bAsB += d.b == c.b;
      if (asA != 1 || asB > 1 || bAsB != 1) return false;
      if (asB == 0) ++starts;
    }
    if (starts > (allowOpen ? 1 : 0)) return false;
    // One cycle (or chain): walk a -> b from the start and meet every corner.
    size_t first = 0;
    if (starts)
      for (size_t i = 0; i < fan.size(); ++i) {
        bool isB = false;
        for (const FanCorner& d : fan) isB |= d.b == fan[i].a;
        if (!isB) first = i;
      }
    size_t walked = 1;
    for (uint32_t at = fan[first].b; walked < fan.size(); ++walked) {
      size_t i = 0;
      while (i < fan.size() && fan[i].a != at) ++i;
      if (i == fan.size() || i == first) break;
      at = fan[i].b;
    }
    return walked == fan.size() && fan.size() >= (starts ? 2u : 3u);
  }

  /// Which corner of fanU_ takes the area of each triangle a collapse onto @a w removes:
  /// (u, w, x) goes to the corner (u, x, .), (u, y, w) to the corner (., y) (indices).
  struct Move {
    size_t from = 0, to = 0;
  };
  struct Inheritance {
    Move first, second;
  };
  Inheritance inheritance(uint32_t w) const {
    Inheritance h;
    for (size_t i = 0; i < fanU_.size(); ++i) {
      if (fanU_[i].a == w) h.first.from = i;
      if (fanU_[i].b == w) h.second.from = i;
    }
    for (size_t i = 0; i < fanU_.size(); ++i) {
      if (fanU_[i].a == fanU_[h.first.from].b) h.first.to = i;
      if (fanU_[i].b == fanU_[h.second.from].a) h.second.to = i;
    }
    return h;
  }

  bool isFrozen(uint32_t v) const { return o_.frozen && (*o_.frozen)[v]; }

  static bool contains(const std::vector<FanCorner>& fan, uint32_t v) {
    for (const FanCorner& c : fan)
      if (c.a == v || c.b == v) return true;
    return false;
  }

  /// Collapse @a u onto the neighbour that leaves the best-shaped triangles, if any collapse
  /// is allowed; mark the neighbourhood dirty in @a next.
  bool collapseVertex(uint32_t u, std::vector<uint8_t>& next) {
    if (around_[u].empty() || isFrozen(u) || !fanOf(u, fanU_, false)) return false;
    double fanError = 0;
    for (const FanCorner& c : fanU_) fanError = std::max(fanError, error_[c.triangle]);
    if (fanError > o_.maxError) return false;
    const Vec3 pu = points_[u];
    uint32_t best = kNone;
    double bestQuality = o_.minQuality;
    // Each candidate's tests, cheapest first.
    for (const FanCorner& candidate : fanU_) {
      const uint32_t w = candidate.a;
      if (isFrozen(w) || around_[w].size() + fanU_.size() - 4 > o_.maxValence) continue;
      // w against every plane u's region had (and its own): the error the collapse adds.
      Quadric q = quadric_[u];
      q += quadric_[w];
      const Vec3 pw = points_[w];
      if (fanError + q.rmsDistance(pw) > o_.maxError) continue;
      // The triangles (w, a, b) that replace (u, a, b): none turned, degenerate or worse
      // shaped than the best candidate's, u near each, and each centroid near the planes of
      // the original surface it covers (with the two removed triangles' next to them).
      const Inheritance heirs = inheritance(w);
      double worstQuality = 1, distance = 0;
      bool ok = true;
      for (size_t i = 0; i < fanU_.size(); ++i) {
        const FanCorner& c = fanU_[i];
        if (c.a == w || c.b == w) continue;
        const Vec3 &pa = points_[c.a], &pb = points_[c.b];
        const Vec3 before = cross(pa - pu, pb - pu), after = cross(pa - pw, pb - pw);
        const double lb = length(before), la = length(after);
        worstQuality = std::min(worstQuality, quality(pw, pa, pb));
        if (la == 0 || dot(before, after) < o_.minNormalCosine * lb * la ||
            worstQuality < bestQuality) {
          ok = false;
          break;
        }
        Quadric covered = cover_[c.triangle];
        if (i == heirs.first.to) covered += cover_[fanU_[heirs.first.from].triangle];
        if (i == heirs.second.to) covered += cover_[fanU_[heirs.second.from].triangle];
        distance = std::max({distance, std::fabs(dot(pu - pw, after)) / la,
                             covered.rmsDistance((pw + pa + pb) / 3)});
      }
      if (!ok || (worstQuality == bestQuality && best != kNone) ||
          fanError + distance > o_.maxError)
        continue;
      // Topology: w's triangles one fan, u's and w's common neighbours the two opposite
      // corners (the link condition), and no (w, a, b) there already.
      if (!fanOf(w, fanW_, true)) continue;
      size_t common = 0;
      for (const FanCorner& c : fanU_) common += contains(fanW_, c.a);
      if (common != 2) continue;
      for (const FanCorner& c : fanU_)
        for (const FanCorner& d : fanW_)
          if (c.a != w && c.b != w && ((d.a == c.a && d.b == c.b) || (d.a == c.b && d.b == c.a)))
            ok = false;
      if (ok) best = w, bestQuality = worstQuality;
    }
    if (best == kNone) return false;
    quadric_[best] += quadric_[u];
    const Inheritance heirs = inheritance(best);
    cover_[fanU_[heirs.first.to].triangle] += cover_[fanU_[heirs.first.from].triangle];
    cover_[fanU_[heirs.second.to].triangle] += cover_[fanU_[heirs.second.from].triangle];
    collapse(u, best, fanError, next);
    return true;
  }

  /// Remove @a u, its triangles now @a w's, those with both gone; theirs get @a error (the
  /// largest starting error of the region they cover).
  void collapse(uint32_t u, uint32_t w, double error, std::vector<uint8_t>& next) {
    for (uint32_t t : around_[u]) {
      auto& tri = triangles_[t];
      if (tri[0] == w || tri[1] == w || tri[2] == w) {
        alive_[t] = 0;
        for (uint32_t v : tri)
          if (v != u) {
            auto& list = around_[v];
            list.erase(std::find(list.begin(), list.end(), t));
          }
        continue;
      }
      for (uint32_t& v : tri)
        if (v == u) v = w;
      error_[t] = error;
      around_[w].push_back(t);
    }
    around_[u].clear();
    next[w] = 1;
    for (uint32_t t : around_[w])
      for (uint32_t v : triangles_[t]) next[v] = 1;
  }

  const SimplifyOptions& o_;
  std::vector<Vec3> points_;
  std::vector<std::array<uint32_t, 3>> triangles_;
  std::vector<double> error_;
  std::vector<uint8_t> alive_;
  std::vector<std::vector<uint32_t>> around_;  ///< each vertex's live triangles
  std::vector<Quadric> quadric_;  ///< each vertex's planes and those of the vertices it took
  std::vector<Quadric> cover_;    ///< the planes of the original surface each triangle covers
  std::vector<FanCorner> fanU_, fanW_;
};

}  // namespace

TriangleMesh simplifyMesh(const TriangleMesh& mesh, const std::vector<float>& triangleError,
                          const SimplifyOptions& options, SimplifyStats* stats,
                          std::vector<uint32_t>* source) {
  SimplifyStats local;
  SimplifyStats& s = stats ? *stats : local;
  s = {};
  Simplifier simplifier(mesh, triangleError, options);
  simplifier.run(s);
  return simplifier.result(source);
}

}  // namespace nuoffset
