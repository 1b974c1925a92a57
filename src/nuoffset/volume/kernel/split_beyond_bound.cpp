// The bounded mesher's local refinement (kernel/split_beyond_bound.h): mark the edges of the
// triangles beyond the bound, place their midpoints, split every triangle on a marked edge,
// measure the pieces, and go again on what is still beyond; then unfold the pieces that cross.
#include "nuoffset/volume/kernel/split_beyond_bound.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <unordered_map>
#include <unordered_set>

#include "nuoffset/volume/kernel/feature_voxels.h"
#include "nuoffset/volume/kernel/mesh_crossings.h"
#include "nuoffset/volume/kernel/trilinear_field.h"
#include "nuoffset/volume/probe.h"

namespace nuoffset::kernel {
namespace {

uint64_t edgeKey(uint32_t a, uint32_t b) {
  if (a > b) std::swap(a, b);
  return (uint64_t(a) << 32) | b;
}

openvdb::Coord cellOf(const openvdb::math::Transform& xform, const Vec3& world) {
  return kernel::cellOf(xform.worldToIndex(openvdb::Vec3d(world.x, world.y, world.z)));
}

class SplitBeyondBound {
 public:
  SplitBeyondBound(TriangleMesh& mesh, std::vector<float>& perTriangle, const SplitContext& c)
      : mesh_(mesh), perTriangle_(perTriangle), c_(c) {}

  SplitStats run(std::vector<uint32_t> beyond) {
    SplitStats st;
    firstMidpoint_ = mesh_.vertices.size();
    if (!beyond.empty()) find_outside();
    for (; st.rounds < kSplitRounds && !beyond.empty(); ++st.rounds) {
      mark_edges(beyond);
      if (order_.empty()) break;  // every edge left is kept whole (within)
      place_midpoints();
      std::vector<uint32_t> whole;  // beyond, with no edge marked: as they were
      std::vector<uint32_t> pieces = split_triangles(beyond, whole);
      st.edges += midpoints_.size();
      beyond = still_beyond(measure_pieces(pieces));
      beyond.insert(beyond.end(), whole.begin(), whole.end());
      std::sort(beyond.begin(), beyond.end());
    }
    if (c_.writtenScale && st.edges) unfold_crossing_pieces(beyond, st);
    st.beyond = beyond.size();
    return st;
  }

 private:
  /// What SplitContext::within keeps as it is: the corners outside it, and the edge between
  /// the two corners inside of each triangle with one outside (the only kind that shares an
  /// edge with a triangle wholly inside). Found once: every piece of a split lies inside, so
  /// the rounds change neither (a midpoint, appended after them, is inside).
  void find_outside() {
    if (!c_.within) return;
    outside_.resize(mesh_.vertices.size());
    tbb::parallel_for(size_t(0), outside_.size(), [&](size_t v) {
      outside_[v] = !c_.within->containsHalfOpen(mesh_.vertices[v]);
    });
    for (const auto& tri : mesh_.triangles) {
      const int n = outside_[tri[0]] + outside_[tri[1]] + outside_[tri[2]];
      if (n != 1) continue;
      const int k = outside_[tri[0]] ? 1 : outside_[tri[1]] ? 2 : 0;  // the inside edge's start
      blocked_.insert(edgeKey(tri[size_t(k)], tri[size_t((k + 1) % 3)]));
    }
  }

  bool isOutside(uint32_t v) const { return v < outside_.size() && outside_[v]; }

  /// Every edge of @a beyond that SplitContext::within allows gets a midpoint slot (its
  /// vertex index, in first-seen order).
  void mark_edges(const std::vector<uint32_t>& beyond) {
    midpoints_.clear();
    order_.clear();
    for (uint32_t t : beyond) {
      const auto& tri = mesh_.triangles[t];
      if (isOutside(tri[0]) || isOutside(tri[1]) || isOutside(tri[2])) continue;
      for (int k = 0; k < 3; ++k) {
        const uint64_t key = edgeKey(tri[size_t(k)], tri[size_t((k + 1) % 3)]);
        if (blocked_.count(key)) continue;
        if (midpoints_.emplace(key, uint32_t(mesh_.vertices.size() + order_.size())).second)
          order_.push_back(key);
      }
    }
  }

  /// The midpoints, moved onto the trilinear zero crossing, appended to the vertices.
  void place_midpoints() {
    const openvdb::math::Transform& xform = c_.grid->transform();
    const size_t first = mesh_.vertices.size();
    mesh_.vertices.resize(first + order_.size());
    tbb::parallel_for(size_t(0), order_.size(), [&](size_t i) {
      TrilinearField field{c_.grid->getConstAccessor()};
      const Vec3 mid = middle_of(order_[i]);
      const openvdb::Vec3d p = projectOntoZero(
          field, xform.worldToIndex(openvdb::Vec3d(mid.x, mid.y, mid.z)), c_.projectionSteps);
      const openvdb::Vec3d w = xform.indexToWorld(p);
      const Vec3 moved{w.x(), w.y(), w.z()};
      mesh_.vertices[first + i] = !c_.within || c_.within->containsHalfOpen(moved) ? moved : mid;
    });
    edgeOf_.insert(edgeOf_.end(), order_.begin(), order_.end());
    placedAt_.insert(placedAt_.end(), mesh_.vertices.begin() + long(first), mesh_.vertices.end());
  }

  /// Move each midpoint of a piece that crosses another triangle as written back toward its
  /// edge's middle: halfway first, then all the way (where all of them are there, their
  /// edges' midpoints instead, up the rounds); recheck, and measure the pieces around what
  /// moved; @a beyond becomes what is then beyond.
  void unfold_crossing_pieces(std::vector<uint32_t>& beyond, SplitStats& st) {
    // Per midpoint: where it was placed (0), halfway back (kHalfway) or at its edge's middle.
    std::vector<uint8_t> back(edgeOf_.size(), 0);
    std::vector<uint32_t> crossing;
    for (int pass = 0; pass < kUnfoldPasses; ++pass) {
      crossing = crossingTriangles(mesh_, *c_.writtenScale);
      // Each corner of a crossing triangle one step back per pass, however many it is in.
      std::vector<uint32_t> corners;
      for (uint32_t t : crossing)
        corners.insert(corners.end(), mesh_.triangles[t].begin(), mesh_.triangles[t].end());
      std::sort(corners.begin(), corners.end());
      corners.erase(std::unique(corners.begin(), corners.end()), corners.end());
      bool marked = false;
      for (uint32_t v : corners) marked = mark_back(v, back) || marked;
      if (!marked) break;
      // In creation order: an edge's ends are placed before its midpoint.
      for (size_t i = 0; i < edgeOf_.size(); ++i)
        if (back[i])
          mesh_.vertices[firstMidpoint_ + i] = back[i] == kHalfway
                                                   ? (placedAt_[i] + middle_of(edgeOf_[i])) * 0.5
                                                   : middle_of(edgeOf_[i]);
      crossing.clear();
    }
    const size_t moved = size_t(back.size() - size_t(std::count(back.begin(), back.end(), 0)));
    if (!crossing.empty() || moved) {
      if (crossing.empty()) crossing = crossingTriangles(mesh_, *c_.writtenScale);
      for (uint32_t t : crossing) st.crossingPieces += isPiece(t);
    }
    st.unfolded = moved;
    st.halfway = size_t(std::count(back.begin(), back.end(), kHalfway));
    if (!st.unfolded) return;
    std::vector<uint32_t> around, pieces;
    for (uint32_t t = 0; t < mesh_.triangles.size(); ++t) {
      if (!isPiece(t)) continue;
      pieces.push_back(t);
      for (uint32_t v : mesh_.triangles[t])
        if (v >= firstMidpoint_ && back[v - firstMidpoint_]) {
          around.push_back(t);
          break;
        }
    }
    measure_pieces(around);
    // What is beyond now: the whole triangles as they were, and the pieces measured afresh.
    std::vector<uint32_t> next;
    for (uint32_t t : beyond)
      if (!isPiece(t)) next.push_back(t);
    const std::vector<uint32_t> piecesBeyond = still_beyond(pieces);
    next.insert(next.end(), piecesBeyond.begin(), piecesBeyond.end());
    std::sort(next.begin(), next.end());
    beyond.swap(next);
  }

  /// Midpoint @a v one step further back (halfway, then to its edge's middle), or, if it is
  /// there already, its edge's ends that are midpoints, up the rounds. \return whether one
  /// moved.
  bool mark_back(uint32_t v, std::vector<uint8_t>& back) const {
    if (v < firstMidpoint_) return false;
    const size_t i = v - firstMidpoint_;
    if (back[i] < kAtMiddle) {
      ++back[i];
      return true;
    }
    const bool a = mark_back(uint32_t(edgeOf_[i] >> 32), back);
    return mark_back(uint32_t(edgeOf_[i] & 0xffffffffu), back) || a;
  }
  static constexpr uint8_t kHalfway = 1, kAtMiddle = 2;

  Vec3 middle_of(uint64_t edge) const {
    return (mesh_.vertices[uint32_t(edge >> 32)] + mesh_.vertices[uint32_t(edge & 0xffffffffu)]) *
           0.5;
  }

  bool isPiece(uint32_t t) const {
    const auto& tri = mesh_.triangles[t];
    return std::max({tri[0], tri[1], tri[2]}) >= firstMidpoint_;
  }

  /// Every triangle with a marked edge replaced in place by its pieces (the corner triangles
  /// of its split edges and what is left between). \return the pieces' indices; @a whole gets
  /// the new indices of the triangles of @a beyond that have no marked edge.
  std::vector<uint32_t> split_triangles(const std::vector<uint32_t>& beyond,
                                        std::vector<uint32_t>& whole) {
    std::vector<uint8_t> wasBeyond(mesh_.triangles.size(), 0);
    for (uint32_t t : beyond) wasBeyond[t] = 1;
    std::vector<std::array<uint32_t, 3>> triangles;
    std::vector<float> error;
    std::vector<uint32_t> pieces;
    triangles.reserve(mesh_.triangles.size() + 3 * midpoints_.size());
    error.reserve(triangles.capacity());
    auto add = [&](uint32_t a, uint32_t b, uint32_t e) {
      pieces.push_back(uint32_t(triangles.size()));
      triangles.push_back({a, b, e});
      error.push_back(0.f);
    };
    for (size_t t = 0; t < mesh_.triangles.size(); ++t) {
      const auto& v = mesh_.triangles[t];
      std::array<int64_t, 3> m{};  // midpoint of edge (v[k], v[k+1]), or -1
      int marked = 0;
      for (int k = 0; k < 3; ++k) {
        const auto it = midpoints_.find(edgeKey(v[size_t(k)], v[size_t((k + 1) % 3)]));
        m[size_t(k)] = it == midpoints_.end() ? -1 : int64_t(it->second);
        marked += it != midpoints_.end();
      }
      if (!marked) {
        if (wasBeyond[t]) whole.push_back(uint32_t(triangles.size()));
        triangles.push_back(v);
        error.push_back(perTriangle_[t]);
        continue;
      }
      // Turn the corners so that edge 0 is marked and, with two marked, edge 2 is not.
      int r = 0;
      while (m[size_t(r)] < 0 || (marked == 2 && m[size_t((r + 1) % 3)] < 0)) ++r;
      const uint32_t a = v[size_t(r)], b = v[size_t((r + 1) % 3)], e = v[size_t((r + 2) % 3)];
      const uint32_t mab = uint32_t(m[size_t(r)]);
      if (marked == 1) {
        add(a, mab, e), add(mab, b, e);
      } else if (marked == 2) {
        const uint32_t mbe = uint32_t(m[size_t((r + 1) % 3)]);
        add(mab, b, mbe), add(a, mab, mbe), add(a, mbe, e);
      } else {
        const uint32_t mbe = uint32_t(m[size_t((r + 1) % 3)]);
        const uint32_t mea = uint32_t(m[size_t((r + 2) % 3)]);
        add(a, mab, mea), add(mab, b, mbe), add(mea, mbe, e), add(mab, mbe, mea);
      }
    }
    mesh_.triangles.swap(triangles);
    perTriangle_.swap(error);
    return pieces;
  }

  /// The pieces' measured deviation (world units), into perTriangle; \return the pieces.
  const std::vector<uint32_t>& measure_pieces(const std::vector<uint32_t>& pieces) {
    TriangleMesh sub;  // the pieces on their own vertices
    std::unordered_map<uint32_t, uint32_t> local;
    for (uint32_t t : pieces) {
      std::array<uint32_t, 3> tri{};
      for (int k = 0; k < 3; ++k) {
        const uint32_t v = mesh_.triangles[t][size_t(k)];
        const auto [it, fresh] = local.emplace(v, uint32_t(sub.vertices.size()));
        if (fresh) sub.vertices.push_back(mesh_.vertices[v]);
        tri[size_t(k)] = it->second;
      }
      sub.triangles.push_back(tri);
    }
    std::vector<float> per;
    measureMeshDeviation(sub, *c_.grid, c_.normals, &per, c_.nearFeatures, c_.kinks);
    for (size_t i = 0; i < pieces.size(); ++i) perTriangle_[pieces[i]] = per[i];
    return pieces;
  }

  /// The pieces beyond the bound, except where every corner's cell lies at a sharp feature
  /// or next to one (the sharp-feature rule bounds those).
  std::vector<uint32_t> still_beyond(const std::vector<uint32_t>& pieces) const {
    std::optional<openvdb::tree::ValueAccessor<const openvdb::BoolTree>> near;
    if (c_.nearFeatures) near.emplace(*c_.nearFeatures);
    std::vector<uint32_t> out;
    for (uint32_t t : pieces) {
      if (perTriangle_[t] <= c_.maxDeviation) continue;
      bool allAtFeatures = bool(near);
      for (int k = 0; k < 3 && allAtFeatures; ++k)
        allAtFeatures = cellNearFeature(
            *near, cellOf(c_.grid->transform(), mesh_.vertices[mesh_.triangles[t][size_t(k)]]));
      if (!allAtFeatures) out.push_back(t);
    }
    return out;
  }

  TriangleMesh& mesh_;
  std::vector<float>& perTriangle_;
  const SplitContext& c_;
  std::unordered_map<uint64_t, uint32_t> midpoints_;  ///< edge -> its midpoint's vertex
  std::vector<uint64_t> order_;                       ///< the marked edges, in order
  std::vector<uint8_t> outside_;          ///< per vertex at the start (find_outside); empty: none
  std::unordered_set<uint64_t> blocked_;  ///< edges kept whole (find_outside)
  size_t firstMidpoint_ = 0;              ///< the first new vertex
  std::vector<uint64_t> edgeOf_;          ///< per new vertex, from firstMidpoint_: its edge
  std::vector<Vec3> placedAt_;            ///< per new vertex: where place_midpoints put it
};

}  // namespace

SplitStats splitBeyondBound(TriangleMesh& mesh, std::vector<float>& perTriangle,
                            std::vector<uint32_t> beyond, const SplitContext& context) {
  return SplitBeyondBound(mesh, perTriangle, context).run(std::move(beyond));
}

}  // namespace nuoffset::kernel
