// The tiles' voxelizer: meshToVolume (unsigned) on the triangles near a box, clipped to it,
// then every band value re-measured against the whole triangles and signed by ray parity.
#include "nuoffset/volume/voxelize_region.h"

#include <tbb/parallel_for.h>

#include <openvdb/tools/ChangeBackground.h>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/Morphology.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <memory>
#include <unordered_map>

#include "nuoffset/errors.h"
#include "nuoffset/volume/kernel/column_parity.h"
#include "nuoffset/volume/kernel/triangle_subset.h"
#include "nuoffset/volume/kernel/voxelizer_lattice.h"

namespace nuoffset {

namespace {

using kernel::ClippedPieces;
using kernel::IndexSpaceSubset;
using kernel::ProgressInterrupter;
using kernel::trianglesNear;
using kernel::voxelizerTransform;
using FloatLeaf = openvdb::FloatTree::LeafNodeType;

/// Most passes of NearestTriangleRelaxation (later passes visit only changed leaves).
constexpr int kRelaxPasses = 16;

/// Grows meshToVolume's narrow band to the level set's widths and mends its distances into
/// the distance to the nearest triangle.
///
/// meshToVolume's values are distances to *a* triangle, found through neighbours limited by
/// Manhattan distance: up to a voxel above the nearest one's (a sphere: 0.15 voxel; a frame:
/// 1.0), and a value is not always its own index's distance. grow() adds the band layer by
/// layer from its voxels' triangles; run() relaxes: each active voxel tries its own and its
/// 26 neighbours' triangles (each once), then walks the surface: while the nearest point of
/// its best triangle lies on that triangle's boundary, the triangles around the boundary's
/// vertices may be nearer. Passes repeat (Jacobi: each reads the last) over the leaves whose
/// neighbourhood changed, until none improves. A value only ever becomes the distance to
/// another, nearer triangle, in meshToVolume's own arithmetic.
class NearestTriangleRelaxation {
 public:
  NearestTriangleRelaxation(openvdb::FloatTree& dist, openvdb::Int32Tree& index,
                            const IndexSpaceSubset& mesh, float voxelSize)
      : dist_(dist), index_(index), mesh_(mesh), voxelSize_(voxelSize) {
    buildVertexRings();
    buildTriangleBounds();
  }

  /// Relax until no value improves or @a maxPasses. \return the passes that improved one.
  int run(int maxPasses) {
    collectLeaves();
    std::vector<char> dirty(leaves_.size(), 1);
    int improving = 0;
    for (int pass = 0; pass < maxPasses; ++pass) {
      std::vector<char> changed(leaves_.size(), 0);
      relaxLeaves(dirty, changed);
      if (std::find(changed.begin(), changed.end(), 1) == changed.end()) break;
      ++improving;
      commit(changed);
      dirty = leavesNear(changed);
    }
    return improving;
  }

  /// Grow the band face by face within @a box (voxel indices): a voxel next to the band
  /// gets the nearest of its 26 neighbours' triangles (and the walk) and joins it while that
  /// distance is below its side's width plus one voxel (@a exteriorVoxels outside,
  /// @a interiorVoxels inside, by @a parity), until a layer adds none. Then run(): each
  /// voxel is only as good as the layer it grew from.
  void grow(const openvdb::CoordBBox& box, const kernel::ColumnParity& parity,
            double exteriorVoxels, double interiorVoxels) {
    using BoolLeaf = openvdb::BoolTree::LeafNodeType;
    auto front = std::make_unique<openvdb::BoolTree>(false);
    front->topologyUnion(dist_);
    while (!front->empty()) {
      openvdb::BoolTree candidates(*front);
      openvdb::tools::dilateActiveValues(candidates, 1, openvdb::tools::NN_FACE,
                                         openvdb::tools::IGNORE_TILES);
      candidates.topologyDifference(dist_);
      candidates.clip(box);
      std::vector<BoolLeaf*> leaves;
      candidates.getNodes(leaves);
      if (leaves.empty()) break;
      // One slot per candidate voxel (leaf by leaf, in its iteration order), not per leaf
      // voxel: a front is a sheet one voxel thick.
      std::vector<size_t> start(leaves.size() + 1, 0);
      for (size_t n = 0; n < leaves.size(); ++n)
        start[n + 1] = start[n] + leaves[n]->onVoxelCount();
      struct Grown {
        float value;
        int32_t triangle;  ///< -1: stays out of the band
      };
      std::vector<Grown> grown(start.back());
      std::vector<char> grew(leaves.size(), 0);  // a voxel of the leaf joins the band
      tbb::parallel_for(tbb::blocked_range<size_t>(0, leaves.size(), 4),
                        [&](const tbb::blocked_range<size_t>& r) {
                          openvdb::tree::ValueAccessor<const openvdb::Int32Tree> idx(index_);
                          std::vector<int32_t> block(1000);
                          for (size_t n = r.begin(); n != r.end(); ++n) {
                            fillIndexBlock(idx, leaves[n]->origin(), block.data());
                            Grown* out = grown.data() + start[n];  // a leaf may have no candidates
                            for (auto it = leaves[n]->cbeginValueOn(); it; ++it, ++out) {
                              const openvdb::Coord c = it.getCoord();
                              const int centre = blockCentre(it.pos());
                              const openvdb::Vec3d p(c.x(), c.y(), c.z());
                              const bool in = parity.inside(c.x(), c.y(), double(c.z()));
                              const double width = (in ? interiorVoxels : exteriorVoxels) + 1;
                              Best best{float(width) * voxelSize_, -1};
                              tryNeighbours(block.data(), centre, p, best);
                              *out = {0.0f, -1};
                              if (best.triangle < 0) continue;
                              walk(p, best);
                              *out = {marked(best), best.triangle};
                              grew[n] = 1;
                            }
                          }
                        });
      // New leaves one by one, then their voxels in parallel.
      auto next = std::make_unique<openvdb::BoolTree>(false);
      std::vector<std::array<void*, 3>> into(leaves.size(), {nullptr, nullptr, nullptr});
      for (size_t n = 0; n < leaves.size(); ++n) {
        if (!grew[n]) continue;
        const openvdb::Coord o = leaves[n]->origin();
        into[n] = {dist_.touchLeaf(o), index_.touchLeaf(o), next->touchLeaf(o)};
      }
      tbb::parallel_for(tbb::blocked_range<size_t>(0, leaves.size(), 16),
                        [&](const tbb::blocked_range<size_t>& r) {
                          for (size_t n = r.begin(); n != r.end(); ++n) {
                            if (!into[n][0]) continue;
                            auto* d = static_cast<FloatLeaf*>(into[n][0]);
                            auto* x = static_cast<IndexLeaf*>(into[n][1]);
                            auto* f = static_cast<BoolLeaf*>(into[n][2]);
                            const Grown* in = grown.data() + start[n];
                            for (auto it = leaves[n]->cbeginValueOn(); it; ++it, ++in) {
                              if (in->triangle < 0) continue;
                              d->setValueOn(it.pos(), in->value);
                              x->setValueOn(it.pos(), in->triangle);
                              f->setValueOn(it.pos(), true);
                            }
                          }
                        });
      front = std::move(next);
    }
  }

 private:
  using IndexLeaf = openvdb::Int32Tree::LeafNodeType;

  void collectLeaves() {
    leaves_.clear();
    leafAt_.clear();
    leaves_.reserve(dist_.leafCount());
    dist_.getNodes(leaves_);
    indexLeaves_.resize(leaves_.size());
    leafAt_.reserve(leaves_.size());
    for (size_t n = 0; n < leaves_.size(); ++n) {
      indexLeaves_[n] = index_.probeLeaf(leaves_[n]->origin());
      leafAt_.emplace(leaves_[n]->origin(), n);
    }
    nextValue_.reset(new float[FloatLeaf::SIZE * leaves_.size()]);
    nextIndex_.reset(new int32_t[FloatLeaf::SIZE * leaves_.size()]);
  }

  /// The subset's triangles (subset indices) around each vertex of the whole mesh.
  void buildVertexRings() {
    ringStart_.assign(mesh_.mesh.vertices.size() + 1, 0);
    for (uint32_t t : mesh_.triangles)
      for (uint32_t v : mesh_.mesh.triangles[t]) ++ringStart_[v + 1];
    for (size_t v = 0; v + 1 < ringStart_.size(); ++v) ringStart_[v + 1] += ringStart_[v];
    ring_.resize(ringStart_.back());
    std::vector<uint32_t> fill(ringStart_.begin(), ringStart_.end() - 1);
    for (size_t n = 0; n < mesh_.triangles.size(); ++n)
      for (uint32_t v : mesh_.mesh.triangles[mesh_.triangles[n]]) ring_[fill[v]++] = uint32_t(n);
  }

  /// Every subset triangle's index-space corners (the adapter's points, read once) and
  /// bounds.
  void buildTriangleBounds() {
    bounds_.resize(mesh_.triangles.size());
    corners_.resize(mesh_.triangles.size());
    for (size_t t = 0; t < bounds_.size(); ++t) {
      for (int k = 0; k < 3; ++k) mesh_.getIndexSpacePoint(t, size_t(k), corners_[t][k]);
      openvdb::BBoxd box(corners_[t][0], corners_[t][0]);
      box.expand(corners_[t][1]);
      box.expand(corners_[t][2]);
      bounds_[t] = box;
    }
  }

  /// Squared distance (index space) from @a p to subset triangle @a t, with the nearest
  /// point's barycentric weights in @a uvw.
  double squaredDistance(int32_t t, const openvdb::Vec3d& p, openvdb::Vec3d& uvw) const {
    const auto& c = corners_[size_t(t)];
    return (p - openvdb::math::closestPointOnTriangleToPoint(c[0], c[2], c[1], p, uvw)).lengthSqr();
  }

  /// A lower bound of the squared distance from @a p to triangle @a t: to its bounds.
  double squaredBoundsDistance(int32_t t, const openvdb::Vec3d& p) const {
    const openvdb::BBoxd& b = bounds_[size_t(t)];
    double d2 = 0;
    for (int a = 0; a < 3; ++a) {
      const double d = std::max({b.min()[a] - p[a], 0.0, p[a] - b.max()[a]});
      d2 += d * d;
    }
    return d2;
  }

  /// The voxel's best (value world units, triangle, nearest point's weights) so far.
  struct Best {
    float value;
    int32_t triangle;
    openvdb::Vec3d uvw{1, 0, 0};
    bool onBoundary = false;
  };

  /// A value as stored while the relaxation runs: its magnitude is the distance (world
  /// units), and its sign bit says "settled": the exact distance to the stored triangle, whose
  /// nearest point lies inside that triangle (so the walk would not leave it). Unsigned
  /// distances are never negative, so the bit is free until the parity sign replaces it.
  static float marked(const Best& best) {
    return best.triangle >= 0 && !best.onBoundary ? -best.value : best.value;
  }
  static bool isSettled(float stored) { return std::signbit(stored); }

  static bool onBoundary(const openvdb::Vec3d& uvw) {
    return std::min({uvw[0], uvw[1], uvw[2]}) <= 1e-9;
  }

  /// The voxel's own triangle: its distance when nearer than the stored value (which may be
  /// another triangle's), and its nearest point's weights for the walk.
  void ownTriangle(const openvdb::Vec3d& p, Best& best) const {
    const float d = float(std::sqrt(squaredDistance(best.triangle, p, best.uvw))) * voxelSize_;
    best.onBoundary = onBoundary(best.uvw);
    best.value = d;  // the whole triangle's (meshToVolume measured a clipped piece)
  }

  /// Try triangle @a t for the voxel at @a p; true when it is nearer.
  bool tryTriangle(int32_t t, const openvdb::Vec3d& p, Best& best) const {
    const double limit = double(best.value) / double(voxelSize_);
    if (squaredBoundsDistance(t, p) >= limit * limit) return false;
    openvdb::Vec3d uvw;
    const float d = float(std::sqrt(squaredDistance(t, p, uvw))) * voxelSize_;
    if (!(d < best.value)) return false;
    best = {d, t, uvw, onBoundary(uvw)};
    return true;
  }

  /// Walk from the best triangle to nearer ones around its nearest point's vertices.
  void walk(const openvdb::Vec3d& p, Best& best) const {
    for (int step = 0; step < 32 && best.onBoundary; ++step) {
      const auto& corners = mesh_.mesh.triangles[mesh_.triangles[size_t(best.triangle)]];
      bool moved = false;
      for (int k = 0; k < 3 && !moved; ++k) {
        if (best.uvw[k] <= 1e-9) continue;  // the nearest point is not at or next to it
        for (uint32_t j = ringStart_[corners[k]]; j < ringStart_[corners[k] + 1] && !moved; ++j)
          moved = tryTriangle(int32_t(ring_[j]), p, best);
      }
      if (!moved) break;
    }
  }

  /// The triangle indices of a leaf and a one-voxel shell around it: block[(x+1) * 100 +
  /// (y+1) * 10 + z+1] for leaf offsets x, y, z in [-1, 8].
  static void fillIndexBlock(openvdb::tree::ValueAccessor<const openvdb::Int32Tree>& idx,
                             const openvdb::Coord& o, int32_t* block) {
    // The 27 leaves around (or the tiles there), each looked up once.
    const IndexLeaf* near[27];
    int32_t tile[27];
    for (int i = 0; i < 27; ++i) {
      const openvdb::Coord q = o.offsetBy((i / 9 - 1) * 8, (i / 3 % 3 - 1) * 8, (i % 3 - 1) * 8);
      near[i] = idx.probeConstLeaf(q);
      tile[i] = near[i] ? 0 : idx.getValue(q);
    }
    // Rows along z: the middle eight values of a row are one leaf's contiguous run.
    const int32_t* data[27];
    for (int i = 0; i < 27; ++i) data[i] = near[i] ? near[i]->buffer().data() : nullptr;
    auto part = [](int v) { return v < 0 ? 0 : v < 8 ? 1 : 2; };
    auto at = [&](int i, int x, int y, int z) {
      return data[i] ? data[i][((x & 7) << 6) | ((y & 7) << 3) | (z & 7)] : tile[i];
    };
    for (int x = -1; x <= 8; ++x)
      for (int y = -1; y <= 8; ++y) {
        const int i = part(x) * 9 + part(y) * 3;
        int32_t* row = block + (x + 1) * 100 + (y + 1) * 10;
        row[0] = at(i, x, y, -1);
        if (data[i + 1])
          std::copy_n(data[i + 1] + (((x & 7) << 6) | ((y & 7) << 3)), 8, row + 1);
        else
          std::fill_n(row + 1, 8, tile[i + 1]);
        row[9] = at(i + 2, x, y, 8);
      }
  }

  /// The place of leaf offset @a i in fillIndexBlock's block.
  static int blockCentre(openvdb::Index i) {
    return (int(i >> 6) + 1) * 100 + (int((i >> 3) & 7) + 1) * 10 + int(i & 7) + 1;
  }

  /// Try the triangles of the 26 neighbours of the block's voxel @a centre for the voxel at
  /// @a p, each once, in the neighbours' order (z outermost, x fastest).
  void tryNeighbours(const int32_t* block, int centre, const openvdb::Vec3d& p, Best& best) const {
    int32_t tried[27];
    int count = 0;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int32_t t = block[size_t(centre + dx * 100 + dy * 10 + dz)];
          if (t < 0 || t == best.triangle) continue;
          bool seen = false;
          for (int k = 0; k < count && !seen; ++k) seen = tried[k] == t;
          if (seen) continue;
          tried[count++] = t;
          tryTriangle(t, p, best);
        }
  }

  /// True when every triangle of the 26 neighbours of the block's voxel @a centre is
  /// @a t or none.
  static bool neighboursShare(const int32_t* block, int centre, int32_t t) {
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int32_t u = block[size_t(centre + dx * 100 + dy * 10 + dz)];
          if (u >= 0 && u != t) return false;
        }
    return true;
  }

  void relaxLeaves(const std::vector<char>& dirty, std::vector<char>& changed) {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, leaves_.size(), 8),
                      [&](const tbb::blocked_range<size_t>& r) {
                        openvdb::tree::ValueAccessor<const openvdb::Int32Tree> idx(index_);
                        std::vector<int32_t> block(1000);
                        for (size_t n = r.begin(); n != r.end(); ++n) {
                          const FloatLeaf& leaf = *leaves_[n];
                          float* value = &nextValue_[n * FloatLeaf::SIZE];
                          int32_t* tri = &nextIndex_[n * FloatLeaf::SIZE];
                          const IndexLeaf* own = indexLeaves_[n];
                          if (!dirty[n] || !own) continue;  // unchanged: never committed
                          std::copy_n(leaf.buffer().data(), FloatLeaf::SIZE, value);
                          std::copy_n(own->buffer().data(), FloatLeaf::SIZE, tri);
                          fillIndexBlock(idx, own->origin(), block.data());
                          for (auto it = leaf.cbeginValueOn(); it; ++it) {
                            const openvdb::Index i = it.pos();
                            const openvdb::Coord c = it.getCoord();
                            const int centre = blockCentre(i);
                            // Settled, and its neighbours offer no other triangle: the
                            // recomputation below would give the same value and triangle.
                            if (isSettled(value[i]) && tri[i] >= 0 &&
                                neighboursShare(block.data(), centre, tri[i]))
                              continue;
                            const float stored = std::fabs(value[i]);
                            const openvdb::Vec3d p(c.x(), c.y(), c.z());
                            Best best{stored, tri[i] >= 0 ? tri[i] : -1};
                            if (best.triangle >= 0) ownTriangle(p, best);
                            tryNeighbours(block.data(), centre, p, best);
                            if (best.triangle >= 0) walk(p, best);
                            if (best.value != stored) changed[n] = 1;
                            value[i] = marked(best);
                            tri[i] = best.triangle;
                          }
                        }
                      });
  }

  void commit(const std::vector<char>& changed) {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, leaves_.size(), 16),
                      [&](const tbb::blocked_range<size_t>& r) {
                        for (size_t n = r.begin(); n != r.end(); ++n) {
                          if (!changed[n]) continue;
                          const float* value = &nextValue_[n * FloatLeaf::SIZE];
                          const int32_t* tri = &nextIndex_[n * FloatLeaf::SIZE];
                          for (openvdb::Index i = 0; i < FloatLeaf::SIZE; ++i)
                            leaves_[n]->setValueOnly(i, value[i]);
                          if (indexLeaves_[n])
                            for (openvdb::Index i = 0; i < FloatLeaf::SIZE; ++i)
                              indexLeaves_[n]->setValueOnly(i, tri[i]);
                        }
                      });
  }

  /// The leaves that are, or touch by a face, a changed leaf.
  std::vector<char> leavesNear(const std::vector<char>& changed) const {
    std::vector<char> dirty(leaves_.size(), 0);
    for (size_t n = 0; n < leaves_.size(); ++n) {
      if (!changed[n]) continue;
      dirty[n] = 1;
      const openvdb::Coord o = leaves_[n]->origin();
      for (int a = 0; a < 3; ++a)
        for (int s : {-8, 8}) {
          openvdb::Coord q = o;
          q[a] += s;
          const auto it = leafAt_.find(q);
          if (it != leafAt_.end()) dirty[it->second] = 1;
        }
    }
    return dirty;
  }

  openvdb::FloatTree& dist_;
  openvdb::Int32Tree& index_;
  const IndexSpaceSubset& mesh_;
  const float voxelSize_;
  std::vector<FloatLeaf*> leaves_;
  std::vector<IndexLeaf*> indexLeaves_;
  std::unordered_map<openvdb::Coord, size_t> leafAt_;  ///< leaf origin -> index in leaves_
  std::unique_ptr<float[]> nextValue_;
  std::unique_ptr<int32_t[]> nextIndex_;
  std::vector<uint32_t> ringStart_, ring_;
  std::vector<openvdb::BBoxd> bounds_;
  std::vector<std::array<openvdb::Vec3d, 3>> corners_;
};

/// Give every voxel of @a tree's leaves the sign of ray parity (active: the unsigned
/// distance negated inside; inactive: -1 inside, +1 outside, for the background change
/// after), and add an inactive leaf-sized tile of -1 for every empty leaf slot of @a box
/// whose centre is inside: the part's interior beyond the band.
void applyParitySign(openvdb::FloatTree& tree, const kernel::ColumnParity& parity,
                     const openvdb::CoordBBox& box) {
  std::vector<FloatLeaf*> leaves;
  leaves.reserve(tree.leafCount());
  tree.getNodes(leaves);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, leaves.size(), 16),
                    [&](const tbb::blocked_range<size_t>& r) {
                      for (size_t n = r.begin(); n != r.end(); ++n) {
                        FloatLeaf& leaf = *leaves[n];
                        for (openvdb::Index i = 0; i < FloatLeaf::SIZE; ++i) {
                          const openvdb::Coord c = leaf.offsetToGlobalCoord(i);
                          if (!box.isInside(c)) continue;
                          const bool in = parity.inside(c.x(), c.y(), double(c.z()));
                          const float v = leaf.getValue(i);
                          if (leaf.isValueOn(i))
                            leaf.setValueOnly(i, in ? -std::fabs(v) : std::fabs(v));
                          else
                            leaf.setValueOnly(i, in ? -1.0f : 1.0f);
                        }
                      }
                    });
  // Empty leaf slots lie a whole band from the surface: one sign each, read at the centre.
  const openvdb::Coord lo(box.min().x() & ~7, box.min().y() & ~7, box.min().z() & ~7);
  const int slabs = (box.max().x() - lo.x()) / 8 + 1;
  std::vector<std::vector<openvdb::Coord>> inside(size_t(std::max(slabs, 0)));
  tbb::parallel_for(tbb::blocked_range<int>(0, slabs), [&](const tbb::blocked_range<int>& r) {
    openvdb::tree::ValueAccessor<const openvdb::FloatTree> acc(tree);
    for (int s = r.begin(); s != r.end(); ++s) {
      const int x = lo.x() + 8 * s;
      for (int y = lo.y(); y <= box.max().y(); y += 8)
        for (int z = lo.z(); z <= box.max().z(); z += 8) {
          const openvdb::Coord o(x, y, z);
          if (acc.probeConstLeaf(o)) continue;
          const openvdb::Coord c = openvdb::Coord(x + 4, y + 4, z + 4);
          const int64_t cx = std::clamp<int64_t>(c.x(), box.min().x(), box.max().x());
          const int64_t cy = std::clamp<int64_t>(c.y(), box.min().y(), box.max().y());
          if (parity.inside(cx, cy, double(c.z()))) inside[size_t(s)].push_back(o);
        }
    }
  });
  for (const auto& slab : inside)
    for (const openvdb::Coord& o : slab) tree.addTile(1, o, -1.0f, false);
}

}  // namespace

openvdb::CoordBBox levelSetBox(const TriangleMesh& mesh, double voxelSize, const BandWidths& band,
                               double zOffset) {
  const Box3 b = mesh.bounds();
  const double grow = std::max(band.exterior, band.interior) + 1;
  auto lo = [&](double v) { return int(std::floor(v / voxelSize - grow)) & ~7; };
  auto hi = [&](double v) { return (int(std::ceil(v / voxelSize + grow)) | 7); };
  return openvdb::CoordBBox(openvdb::Coord(lo(b.min.x), lo(b.min.y), lo(b.min.z - zOffset)),
                            openvdb::Coord(hi(b.max.x), hi(b.max.y), hi(b.max.z - zOffset)));
}

openvdb::FloatGrid::Ptr voxelizeRegion(const TriangleMesh& mesh, double voxelSize,
                                       const BandWidths& band, const openvdb::CoordBBox& region,
                                       const ProgressFn& progress, double zOffset) {
  const openvdb::math::Transform::Ptr xform = voxelizerTransform(mesh, voxelSize, zOffset);
  const float dx = float(xform->voxelSize()[0]);
  const float exterior = float(band.exterior) * dx, interior = float(band.interior) * dx;
  const double widest = std::max(band.exterior, band.interior);
  // One voxel more than asked, for the renormalization's stencil at the region's faces.
  openvdb::CoordBBox grown = region;
  grown.expand(1);
  const double invDx = 1.0 / voxelSize;
  // Distances: only from the triangles within the band of the box (meshToVolume's values are
  // then those of the whole mesh there); unsigned, so that the cut leaves no wrong sign.
  const std::vector<uint32_t> near = trianglesNear(mesh, invDx, zOffset, grown, 2 * widest + 2);
  auto grid = openvdb::FloatGrid::create(exterior);
  grid->setTransform(xform);
  if (!near.empty()) {
    ProgressInterrupter interrupter(progress, "voxelize");
    IndexSpaceSubset adapter{mesh, near, invDx, zOffset};
    // meshToVolume voxelizes whole triangles: a platform-sized face would bring its whole
    // band into every tile. It gets the triangles clipped to the box and its margin, and
    // only finds the band and a first triangle per voxel; the relaxation then measures the
    // distances to the whole triangles, so the clipping leaves no trace in the values.
    openvdb::BBoxd clip(openvdb::Vec3d(grown.min().x(), grown.min().y(), 0),
                        openvdb::Vec3d(grown.max().x(), grown.max().y(), 0));
    clip.expand(widest + 2);
    const ClippedPieces pieces(adapter, clip);
    // meshToVolume's band is the narrower side's; the relaxation grows it to both widths.
    const double seed = std::max(1.0, std::min(band.exterior, band.interior));
    openvdb::Int32Grid index;
    grid = openvdb::tools::meshToVolume<openvdb::FloatGrid>(
        interrupter, pieces, *xform, float(seed), 0.0f,
        openvdb::tools::UNSIGNED_DISTANCE_FIELD | openvdb::tools::DISABLE_RENORMALIZATION |
            openvdb::tools::DISABLE_NARROW_BAND_TRIMMING,
        &index);
    if (interrupter.cancelled()) throw Cancelled("cancelled during voxelization");
    pieces.toSubsetIndices(index.tree());
    // The band grown from meshToVolume's triangles to both widths, then relaxed: the
    // growth's values are distances to real triangles, the relaxation makes them the
    // nearest ones'.
    NearestTriangleRelaxation relaxation(grid->tree(), index.tree(), adapter, dx);
    // Grown as far as meshToVolume's pieces reach, so that a voxel of the box finds its
    // nearest triangle through the band however far outside the box that triangle lies.
    openvdb::CoordBBox reach = grown;
    reach.expand(int(std::ceil(widest)) + 2);
    const kernel::ColumnParity around(mesh, voxelSize, zOffset, reach.min().x(), reach.min().y(),
                                      reach.max().x(), reach.max().y());
    relaxation.grow(reach, around, band.exterior, band.interior);
    relaxation.run(kRelaxPasses);
  }
  openvdb::FloatTree& tree = grid->tree();
  tree.clip(grown);
  // Signs: ray parity over the whole mesh's triangles in each column.
  const kernel::ColumnParity parity(mesh, voxelSize, zOffset, grown.min().x(), grown.min().y(),
                                    grown.max().x(), grown.max().y());
  applyParitySign(tree, parity, grown);
  // The band: exterior and interior widths. No renormalization: the distances are already
  // the nearest triangles' (NearestTriangleRelaxation), and meshToVolume's renormalization step
  // flips voxels near reflex edges (a voxel 0.75 voxel inside a frame's hole, 0.25 from both
  // walls' corner, becomes -0.25).
  {
    std::vector<FloatLeaf*> leaves;
    leaves.reserve(tree.leafCount());
    tree.getNodes(leaves);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, leaves.size(), 16),
                      [&](const tbb::blocked_range<size_t>& r) {
                        for (size_t n = r.begin(); n != r.end(); ++n)
                          for (auto it = leaves[n]->beginValueOn(); it; ++it) {
                            const float v = *it;
                            if (v >= 0 ? !(v < exterior) : !(v > -interior)) it.setValueOff();
                          }
                      });
  }
  tree.root().setBackground(exterior, false);
  openvdb::tools::changeAsymmetricLevelSetBackground(tree, exterior, -interior);
  tree.clip(region);
  tree.prune();  // exact: leaves cut by the region's faces hold both signs
  grid->setGridClass(openvdb::GRID_LEVEL_SET);
  grid->setName("part");
  return grid;
}

}  // namespace nuoffset
