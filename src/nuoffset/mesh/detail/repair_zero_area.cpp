// repairMesh's zero-area phase: coincident corners merged, tiny triangles and needles
// collapsed along their shortest edge, caps removed with their neighbour split (and a piece of
// that split removed with its mirror image, where the two fold over each other).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <iterator>
#include <numeric>
#include <tuple>
#include <unordered_map>
#include <utility>
#include <vector>

#include "nuoffset/mesh/detail/repair_zero_area.h"

namespace nuoffset::detail {

namespace {

/// Collapse the shortest edge (a, b) of each zero-area triangle of @a bad whose length is at
/// most sqrt(@a tol): a is merged into b (the surface moves by at most sqrt(tol)), where
/// - the link condition holds (the vertices adjacent to both are the third vertices of the
///   triangles on the edge), so the surface stays a 2-manifold;
/// - no triangle around a turns over;
/// - no other collapse of this pass touches a, b or their neighbours;
/// - with @a state, neither is settled (all their triangles are in the window).
/// b is the end with the smaller position (x, then y, then z), and the edges are taken
/// shortest first, so that the result does not depend on the vertices' or triangles' order.
/// Triangles left with a repeated vertex are for the caller to remove. \return whether any edge was
/// collapsed.
bool collapseShortEdges(TriangleMesh& m, const std::vector<uint32_t>& bad, double tol,
                        const std::vector<VertexState>* state, MeshRepair& rep) {
  std::vector<std::pair<uint32_t, uint32_t>> edges;  // (a, b): a goes onto b
  for (uint32_t t : bad) {
    const auto& tri = m.triangles[t];
    if (tri[0] == tri[1] || tri[1] == tri[2] || tri[2] == tri[0]) continue;
    int k = 0;
    double shortest = HUGE_VAL;
    for (int i = 0; i < 3; ++i) {
      const Vec3 e = m.vertices[tri[(i + 1) % 3]] - m.vertices[tri[i]];
      const double l2 = dot(e, e);
      if (l2 < shortest) shortest = l2, k = i;
    }
    if (!(shortest <= tol)) continue;
    uint32_t a = tri[k], b = tri[(k + 1) % 3];
    if (state && ((*state)[a] == VertexState::settled || (*state)[b] == VertexState::settled))
      continue;
    const Vec3 &pa = m.vertices[a], &pb = m.vertices[b];
    if (std::make_tuple(pa.x, pa.y, pa.z) < std::make_tuple(pb.x, pb.y, pb.z)) std::swap(a, b);
    edges.push_back({a, b});
  }
  if (edges.empty()) return false;
  // Shortest first, ties by position: an order that does not depend on the numbering either.
  auto key = [&](const std::pair<uint32_t, uint32_t>& e) {
    const Vec3 &pa = m.vertices[e.first], &pb = m.vertices[e.second];
    return std::make_tuple(dot(pa - pb, pa - pb), pb.x, pb.y, pb.z, pa.x, pa.y, pa.z);
  };
  std::sort(edges.begin(), edges.end(),
            [&](const auto& x, const auto& y) { return key(x) < key(y); });
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  const VertexCorners vc(m);
  std::vector<uint8_t> locked(m.vertices.size(), 0);
  std::vector<uint32_t> remap(m.vertices.size());
  std::iota(remap.begin(), remap.end(), 0u);
  auto neighbours = [&](uint32_t v, std::vector<uint32_t>& out) {
    out.clear();
    for (uint32_t i = vc.offset[v]; i < vc.offset[v + 1]; ++i) {
      const auto& tri = m.triangles[vc.corner[i] / 3];
      for (uint32_t w : tri)
        if (w != v) out.push_back(w);
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
  };
  std::vector<uint32_t> na, nb, common, onEdge;
  bool any = false;
  for (const auto& [a, b] : edges) {
    if (locked[a] || locked[b]) continue;
    neighbours(a, na);
    neighbours(b, nb);
    bool free = true;
    for (uint32_t w : na) free &= !locked[w];
    for (uint32_t w : nb) free &= !locked[w];
    if (!free) continue;
    common.clear();
    std::set_intersection(na.begin(), na.end(), nb.begin(), nb.end(), std::back_inserter(common));
    onEdge.clear();
    bool turns = false;
    for (uint32_t i = vc.offset[a]; i < vc.offset[a + 1]; ++i) {
      const uint32_t c = vc.corner[i];
      const auto& tri = m.triangles[c / 3];
      if (tri[0] == b || tri[1] == b || tri[2] == b) {
        for (uint32_t w : tri)
          if (w != a && w != b) onEdge.push_back(w);
        continue;
      }
      const Vec3& p = m.vertices[tri[(c % 3 + 1) % 3]];
      const Vec3& q = m.vertices[tri[(c % 3 + 2) % 3]];
      const Vec3 before = cross(p - m.vertices[a], q - m.vertices[a]);
      const Vec3 after = cross(p - m.vertices[b], q - m.vertices[b]);
      turns |= dot(before, after) <= 0 && length(before) > tol;
    }
    std::sort(onEdge.begin(), onEdge.end());
    onEdge.erase(std::unique(onEdge.begin(), onEdge.end()), onEdge.end());
    if (turns || common != onEdge) continue;
    remap[a] = b;
    locked[a] = locked[b] = 1;
    for (uint32_t w : na) locked[w] = 1;
    for (uint32_t w : nb) locked[w] = 1;
    ++rep.collapsedEdges;
    any = true;
  }
  if (!any) return false;
  for (auto& tri : m.triangles)
    for (uint32_t& v : tri) v = remap[v];
  return true;
}

/// The corners of @a t in increasing order: the same for a triangle and its mirror image.
std::array<uint32_t, 3> cornerSet(std::array<uint32_t, 3> t) {
  std::sort(t.begin(), t.end());
  return t;
}

struct CornerSetHash {
  size_t operator()(const std::array<uint32_t, 3>& k) const {
    return std::hash<uint64_t>()((uint64_t(k[0]) << 42) ^ (uint64_t(k[1]) << 21) ^ k[2]);
  }
};

/// Whether @a u has @a t's corners the other way round.
bool mirrored(const std::array<uint32_t, 3>& t, const std::array<uint32_t, 3>& u) {
  for (int k = 0; k < 3; ++k)
    if (u[k] == t[0]) return u[(k + 1) % 3] == t[2] && u[(k + 2) % 3] == t[1];
  return false;
}

/// Remove each piece of a split whose mirror image is a triangle of @a m, together with that
/// triangle. This happens where a cap (a, b, c)'s middle vertex c already shares an edge with
/// its neighbour (b, a, d)'s far corner d, in a fin (d, c, b) (or (a, c, d)) folded back over
/// the neighbour: a flat pocket, b's (or a's) whole fan being the cap, the neighbour and the
/// fin. The pieces (b, c, d) and (c, a, d) would use edge cd four times; without the piece and
/// its mirror, every edge keeps as many uses each way, and the surface loses only the fold
/// (what is left, (c, a, d), lies in the neighbour's plane and within it).
/// @a inPlace: the split neighbours (their first piece in @a m); @a added: the second pieces
/// (removed from it here); @a remove: m's triangles to drop (the mirrors and pieces set here).
void removeMirroredPieces(const TriangleMesh& m, const std::vector<uint32_t>& inPlace,
                          std::vector<std::array<uint32_t, 3>>& added,
                          std::vector<uint8_t>& remove) {
  // Piece id: a triangle index of m for the first pieces, m.triangles.size() + i for added[i].
  const uint32_t n = uint32_t(m.triangles.size());
  std::unordered_map<std::array<uint32_t, 3>, uint32_t, CornerSetHash> pieces;
  for (uint32_t t : inPlace) pieces.emplace(cornerSet(m.triangles[t]), t);
  for (uint32_t i = 0; i < added.size(); ++i) pieces.emplace(cornerSet(added[i]), n + i);
  std::vector<uint8_t> addedGone(added.size(), 0);
  for (uint32_t u = 0; u < n; ++u) {
    if (remove[u]) continue;
    const auto it = pieces.find(cornerSet(m.triangles[u]));
    if (it == pieces.end() || it->second == u) continue;
    const uint32_t piece = it->second;
    const auto& t = piece < n ? m.triangles[piece] : added[piece - n];
    if (!mirrored(t, m.triangles[u])) continue;
    remove[u] = 1;
    if (piece < n)
      remove[piece] = 1;
    else
      addedGone[piece - n] = 1;
    pieces.erase(it);
  }
  size_t kept = 0;
  for (size_t i = 0; i < added.size(); ++i)
    if (!addedGone[i]) added[kept++] = added[i];
  added.resize(kept);
}

}  // namespace

void removeZeroAreaTriangles(TriangleMesh& m, MeshRepair& rep, double tol,
                             const std::vector<VertexState>* state) {
  for (int pass = 0; pass < 16; ++pass) {
    std::vector<uint32_t> bad;
    for (uint32_t t = 0; t < m.triangles.size(); ++t)
      if (!(doubleArea(m, m.triangles[t]) > tol) && examined(state, m.triangles[t]))
        bad.push_back(t);
    if (bad.empty()) return;
    // Coincident corners: merge them (the edge between them has no length).
    std::vector<uint32_t> remap(m.vertices.size());
    std::iota(remap.begin(), remap.end(), 0u);
    auto root = [&](uint32_t v) {
      while (remap[v] != v) v = remap[v] = remap[remap[v]];
      return v;
    };
    for (uint32_t t : bad) {
      const auto& tri = m.triangles[t];
      for (int k = 0; k < 3; ++k) {
        const uint32_t a = root(tri[k]), b = root(tri[(k + 1) % 3]);
        if (a != b && m.vertices[a].x == m.vertices[b].x && m.vertices[a].y == m.vertices[b].y &&
            m.vertices[a].z == m.vertices[b].z) {
          if (state && (*state)[a] == VertexState::settled && (*state)[b] == VertexState::settled)
            continue;  // both fans partly written: leave the triangle (counted after)
          // The settled one stays (its written triangles use it), else the smaller index.
          const bool keepB = state ? (*state)[b] == VertexState::settled ||
                                         ((*state)[a] != VertexState::settled && b < a)
                                   : b < a;
          remap[keepB ? a : b] = keepB ? b : a;
          ++rep.mergedVertices;
        }
      }
    }
    for (auto& tri : m.triangles)
      for (uint32_t& v : tri) v = root(v);
    // Tiny triangles and needles: collapse the shortest edge where it is not longer than
    // sqrt(tol) (every zero-area triangle whose edges are all longer is a cap, handled next).
    std::vector<uint8_t> remove(m.triangles.size(), 0);
    const bool collapsed = collapseShortEdges(m, bad, tol, state, rep);
    if (collapsed) {
      for (uint32_t t = 0; t < m.triangles.size(); ++t) {
        const auto& tri = m.triangles[t];
        remove[t] = tri[0] == tri[1] || tri[1] == tri[2] || tri[2] == tri[0];
      }
    }
    // Collinear caps: split the neighbour across the long edge at the middle vertex (in a
    // pass without collapses: a cap's middle vertex may have just become its neighbour's
    // neighbour, and the split would then use their edge twice).
    std::unordered_map<uint64_t, uint32_t> wanted;  // directed edge (b -> a) -> cap
    // Ask for the split of the neighbour across cap @a t's long edge (a, b), at the middle
    // vertex opposite it.
    auto wantSplit = [&](uint32_t t) {
      const auto& tri = m.triangles[t];
      int mid = 0;
      double longest = -1;
      for (int k = 0; k < 3; ++k) {
        const double l = length(m.vertices[tri[(k + 1) % 3]] - m.vertices[tri[(k + 2) % 3]]);
        if (l > longest) longest = l, mid = k;
      }
      const uint32_t a = tri[(mid + 1) % 3], b = tri[(mid + 2) % 3];
      wanted.emplace((uint64_t(b) << 32) | a, t);
    };
    for (uint32_t t : bad) {
      const auto& tri = m.triangles[t];
      if (remove[t] || collapsed) continue;
      if (tri[0] == tri[1] || tri[1] == tri[2] || tri[2] == tri[0]) {
        remove[t] = 1;
        continue;
      }
      wantSplit(t);
    }
    // A cap's neighbour across its long edge that is a cap itself, only not zero-area (its
    // edges longer than sqrt(tol), its height over the longest at most that: its vertices on
    // one line with the cap's, as --sharp-features puts them on a concave edge's line), would
    // leave a zero-area piece in the split, and the two would trade places pass after pass.
    // Such a neighbour is taken as a cap too, removed first with its own neighbour split; the
    // cap waits for the next pass.
    std::vector<uint8_t> isCap(wanted.empty() ? 0 : m.triangles.size(), 0);
    for (const auto& [edge, t] : wanted) isCap[t] = 1;
    auto isSliver = [&](const std::array<uint32_t, 3>& tri) {
      double shortest = HUGE_VAL, longest = 0;
      for (int k = 0; k < 3; ++k) {
        const double l = length(m.vertices[tri[(k + 1) % 3]] - m.vertices[tri[k]]);
        shortest = std::min(shortest, l), longest = std::max(longest, l);
      }
      return shortest * shortest > tol && doubleArea(m, tri) <= std::sqrt(tol) * longest;
    };
    for (int round = 0; round < 8 && !wanted.empty(); ++round) {
      std::vector<uint32_t> slivers;
      for (uint32_t t = 0; t < m.triangles.size(); ++t) {
        if (remove[t] || isCap[t] || !examined(state, m.triangles[t])) continue;
        const auto& tri = m.triangles[t];
        for (int k = 0; k < 3; ++k) {
          const auto it = wanted.find((uint64_t(tri[k]) << 32) | tri[(k + 1) % 3]);
          if (it == wanted.end()) continue;
          uint32_t c = 0;
          for (uint32_t x : m.triangles[it->second])
            if (x != tri[k] && x != tri[(k + 1) % 3]) c = x;
          const uint32_t b = tri[k], a = tri[(k + 1) % 3], d = tri[(k + 2) % 3];
          if ((!(doubleArea(m, {b, c, d}) > tol) || !(doubleArea(m, {c, a, d}) > tol)) &&
              isSliver(tri))
            slivers.push_back(t);
          break;
        }
      }
      for (uint32_t t : slivers) {
        isCap[t] = 1;
        wantSplit(t);
      }
      if (slivers.empty()) break;
    }
    std::vector<std::array<uint32_t, 3>> added;
    std::vector<uint32_t> splitInPlace;  // neighbours split: their first piece is in place
    if (!wanted.empty()) {
      for (uint32_t t = 0; t < m.triangles.size(); ++t) {
        if (remove[t]) continue;
        const auto tri = m.triangles[t];
        for (int k = 0; k < 3; ++k) {
          const auto it = wanted.find((uint64_t(tri[k]) << 32) | tri[(k + 1) % 3]);
          // A cap is removed, never split (its neighbour gets the split).
          if (it == wanted.end() || isCap[t] || remove[it->second]) continue;
          // tri = (b, a, d) in rotation; the cap (a, b, c) has c on segment ab.
          const auto& cap = m.triangles[it->second];
          uint32_t c = cap[0];
          for (uint32_t x : cap)
            if (x != tri[k] && x != tri[(k + 1) % 3]) c = x;
          const uint32_t b = tri[k], a = tri[(k + 1) % 3], d = tri[(k + 2) % 3];
          m.triangles[t] = {b, c, d};
          added.push_back({c, a, d});
          splitInPlace.push_back(t);
          remove[it->second] = 1;
          ++rep.splitTriangles;
          wanted.erase(it);
          break;
        }
      }
    }
    if (!splitInPlace.empty()) removeMirroredPieces(m, splitInPlace, added, remove);
    size_t kept = 0;
    for (uint32_t t = 0; t < m.triangles.size(); ++t)
      if (!remove[t])
        m.triangles[kept++] = m.triangles[t];
      else
        ++rep.removedTriangles;
    m.triangles.resize(kept);
    m.triangles.insert(m.triangles.end(), added.begin(), added.end());
  }
}

}  // namespace nuoffset::detail
