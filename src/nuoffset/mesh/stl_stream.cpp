// The window of a streamed STL: weld the piece on, settle the vertices no later piece can
// reach, examine and repair them once, write the triangles whose vertices have all settled.
#include "nuoffset/mesh/stl_stream.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <unordered_map>

#include "nuoffset/atomic_file.h"
#include "nuoffset/detail/stl_record.h"
#include "nuoffset/errors.h"
#include "nuoffset/mesh/validate_mesh.h"

namespace nuoffset {

namespace {

/// A vertex as the file stores it: its three floats' bits (-0 folded into +0).
struct FloatKey {
  uint32_t x, y, z;
  bool operator==(const FloatKey& o) const { return x == o.x && y == o.y && z == o.z; }
};
struct FloatKeyHash {
  size_t operator()(const FloatKey& k) const {
    return size_t((uint64_t(k.x) * 0x9E3779B97F4A7C15ull) ^
                  (uint64_t(k.y) * 0x632BE59BD9B4E019ull) ^ (uint64_t(k.z) * 1315423911ull));
  }
};

FloatKey keyOf(const Vec3& p) {
  auto bits = [](double d) {
    float f = float(d);
    if (f == 0.0f) f = 0.0f;
    uint32_t u;
    std::memcpy(&u, &f, sizeof u);
    return u;
  };
  return {bits(p.x), bits(p.y), bits(p.z)};
}

/// Distance from @a p to @a box (0 inside; an axis the box does not bound adds nothing).
double distanceTo(const Vec3& p, const Box3& box) {
  double d2 = 0;
  for (int i = 0; i < 3; ++i) {
    const double out = std::fmax(box.min[i] - p[i], p[i] - box.max[i]);
    if (out > 0) d2 += out * out;
  }
  return std::sqrt(d2);
}

void addDefects(MeshDefects& total, const MeshDefects& d) {
  total.boundaryEdges += d.boundaryEdges;
  total.nonManifoldEdges += d.nonManifoldEdges;
  total.misorientedEdges += d.misorientedEdges;
  total.nonManifoldVertices += d.nonManifoldVertices;
  total.zeroAreaTriangles += d.zeroAreaTriangles;
  total.selfIntersections += d.selfIntersections;
}

void addRepairs(MeshRepair& total, const MeshRepair& r) {
  total.removedTriangles += r.removedTriangles;
  total.splitTriangles += r.splitTriangles;
  total.mergedVertices += r.mergedVertices;
  total.collapsedEdges += r.collapsedEdges;
  total.splitVertices += r.splitVertices;
}

}  // namespace

class ValidStlStream::Impl {
 public:
  Impl(const std::string& path, const Options& o) : o_(o), file_(path, "STL") {
    char head[80];
    detail::stlHeader(o.header, head);
    file_.out().write(head, 80);
    const uint32_t zero = 0;
    file_.out().write(reinterpret_cast<const char*>(&zero), 4);
    total_.before.selfIntersectionsCounted = total_.after.selfIntersectionsCounted =
        o.countSelfIntersections;
  }

  void add(const TriangleMesh& piece, const std::vector<Box3>& pending) {
    weld(piece);
    settle(pending);
  }

  MeshRepair finish() {
    settle({});
    requireWritable(total_, file_.path());
    if (written_ > UINT32_MAX)
      throw IoError(file_.path() + ": " + std::to_string(written_) +
                    " triangles do not fit a binary STL (at most 4294967295)");
    const uint32_t n = uint32_t(written_);
    file_.out().seekp(80);
    file_.out().write(reinterpret_cast<const char*>(&n), 4);
    file_.commit();
    total_.writtenTriangles = written_;
    return total_;
  }

  size_t pieceTriangles = 0;
  double volume6 = 0;
  size_t largest = 0;
  size_t windowTriangles() const { return window_.triangles.size(); }

 private:
  /// Round @a piece as the file stores it and weld it onto the window's open vertices.
  void weld(const TriangleMesh& piece) {
    const Vec3 o = o_.volumeOrigin;
    for (const auto& t : piece.triangles) {
      const Vec3 a = piece.vertices[t[0]] - o, b = piece.vertices[t[1]] - o,
                 c = piece.vertices[t[2]] - o;
      volume6 += dot(a, cross(b, c));
    }
    pieceTriangles += piece.triangles.size();
    std::unordered_map<FloatKey, uint32_t, FloatKeyHash> index;
    index.reserve(window_.vertices.size() + piece.vertices.size());
    for (uint32_t v = 0; v < window_.vertices.size(); ++v)
      index.emplace(keyOf(window_.vertices[v]), v);
    std::vector<uint32_t> local(piece.vertices.size());
    for (size_t i = 0; i < piece.vertices.size(); ++i) {
      const Vec3 p = roundedToFloat(piece.vertices[i] * o_.scale);
      auto [it, inserted] = index.try_emplace(keyOf(p), uint32_t(window_.vertices.size()));
      if (inserted) {
        window_.vertices.push_back(p);
        state_.push_back(VertexState::open);
      } else if (state_[it->second] != VertexState::open) {  // complete or later
        throw std::logic_error(file_.path() +
                               ": a piece reached a vertex that had settled (the pending "
                               "region or the margin is too small)");
      }
      local[i] = it->second;
    }
    for (const auto& t : piece.triangles)
      window_.triangles.push_back({local[t[0]], local[t[1]], local[t[2]]});
  }

  /// Settle the open vertices beyond the margin of @a pending whose neighbours are beyond it
  /// too (so that every triangle around a settling vertex is ready: a zero-area one is
  /// removed before the vertex is examined, as repairMesh does); examine, repair and write.
  void settle(const std::vector<Box3>& pending) {
    const double margin = o_.margin;
    std::vector<char> beyond(window_.vertices.size(), 1);
    for (uint32_t v = 0; v < window_.vertices.size(); ++v) {
      if (state_[v] != VertexState::open) continue;  // a complete one stays beyond
      const Vec3 p = window_.vertices[v] / o_.scale;
      for (const Box3& b : pending)
        if (distanceTo(p, b) <= margin) {
          beyond[v] = 0;
          break;
        }
    }
    std::vector<char> blocked(window_.vertices.size(), 0);
    for (const auto& t : window_.triangles)
      if (!beyond[t[0]] || !beyond[t[1]] || !beyond[t[2]])
        for (uint32_t v : t) blocked[v] = 1;
    for (uint32_t v = 0; v < window_.vertices.size(); ++v)
      if ((state_[v] == VertexState::open || state_[v] == VertexState::complete) && beyond[v])
        state_[v] = blocked[v] ? VertexState::complete : VertexState::settling;
    const double tol = o_.zeroAreaTolerance;
    MeshRepair round;
    round.before = findWindowDefects(window_, state_, tol);
    round.before.selfIntersections = selfIntersections();
    round.before.selfIntersectionsCounted = o_.countSelfIntersections;
    if (round.before.repairable()) {
      repairWindow(window_, state_, o_.separation, tol, round);
      reroundAndWeld();
      round.after = findWindowDefects(window_, state_, tol);
      round.after.selfIntersections = selfIntersections();
      round.after.selfIntersectionsCounted = o_.countSelfIntersections;
    } else {
      round.after = round.before;
    }
    addDefects(total_.before, round.before);
    addDefects(total_.after, round.after);
    addRepairs(total_, round);
    largest = std::max(largest, window_.triangles.size());
    writeReady();
  }

  /// Triangles whose vertices are all settling or settled, one settling: what this round
  /// writes.
  bool ready(const std::array<uint32_t, 3>& t) const {
    bool any = false;
    for (uint32_t v : t) {
      if (state_[v] == VertexState::open || state_[v] == VertexState::complete) return false;
      any |= state_[v] == VertexState::settling;
    }
    return any;
  }

  /// Intersecting pairs of the window with a ready triangle (0 when not counted).
  size_t selfIntersections() const {
    if (!o_.countSelfIntersections) return 0;
    size_t n = 0;
    for (const auto& p : selfIntersectingPairs(window_))
      n += ready(window_.triangles[p[0]]) || ready(window_.triangles[p[1]]);
    return n;
  }

  /// After a repair: the moved copies rounded as the file stores them, and vertices that
  /// became equal welded (a settled one kept).
  void reroundAndWeld() {
    std::unordered_map<FloatKey, uint32_t, FloatKeyHash> index;
    index.reserve(window_.vertices.size());
    std::vector<uint32_t> remap(window_.vertices.size());
    for (uint32_t v = 0; v < window_.vertices.size(); ++v) {
      window_.vertices[v] = roundedToFloat(window_.vertices[v]);
      auto [it, inserted] = index.try_emplace(keyOf(window_.vertices[v]), v);
      remap[v] = it->second;
      if (!inserted && state_[v] > state_[it->second]) state_[it->second] = state_[v];
    }
    for (auto& t : window_.triangles)
      for (uint32_t& v : t) v = remap[v];
  }

  /// Write the ready triangles, settle their vertices and drop them from the window.
  void writeReady() {
    std::vector<char> buf;
    size_t kept = 0;
    for (const auto& t : window_.triangles) {
      if (!ready(t)) {
        window_.triangles[kept++] = t;
        continue;
      }
      const size_t off = buf.size();
      buf.resize(off + 50);
      detail::stlRecord(window_.vertices[t[0]], window_.vertices[t[1]], window_.vertices[t[2]],
                        buf.data() + off);
      ++written_;
    }
    window_.triangles.resize(kept);
    file_.out().write(buf.data(), std::streamsize(buf.size()));
    if (!file_.out()) throw IoError(file_.path() + ": write failed (disk full?)");
    for (VertexState& s : state_)
      if (s == VertexState::settling) s = VertexState::settled;
    dropUnusedWindowVertices(window_, state_);  // the vertices only written triangles used
  }

  Options o_;
  TemporaryFile file_;
  TriangleMesh window_;  ///< file units, float-valued coordinates
  std::vector<VertexState> state_;
  MeshRepair total_;
  size_t written_ = 0;
};

ValidStlStream::ValidStlStream(const std::string& path, const Options& options)
    : impl_(std::make_unique<Impl>(path, options)) {}
ValidStlStream::~ValidStlStream() = default;

void ValidStlStream::add(const TriangleMesh& piece, const std::vector<Box3>& pending) {
  impl_->add(piece, pending);
}

MeshRepair ValidStlStream::finish() {
  return impl_->finish();
}

size_t ValidStlStream::pieceTriangles() const {
  return impl_->pieceTriangles;
}
double ValidStlStream::signedVolume() const {
  return impl_->volume6 / 6.0;
}
size_t ValidStlStream::windowTriangles() const {
  return impl_->windowTriangles();
}
size_t ValidStlStream::largestWindow() const {
  return impl_->largest;
}

}  // namespace nuoffset
