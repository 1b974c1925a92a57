/// @file normal_recorder.h
/// @brief (internal, volume/) Collects the Hermite normals a morphology kernel finds (the
/// gradient of the input at each voxel's maximiser: DESIGN section 7) into a sparse grid.
/// OpenVDB core only.
#pragma once

#include <tbb/enumerable_thread_specific.h>

#include <openvdb/openvdb.h>

#include <array>
#include <bitset>
#include <memory>
#include <vector>

#include "nuoffset/geometry.h"

namespace nuoffset::kernel {

/// A leaf is stored as one value (an active leaf-sized tile) when every recorded normal
/// lies within this cosine of their mean (0.5 degree): flat faces cost nothing. Otherwise
/// (edges, corners, curved regions) every voxel keeps its own.
constexpr double kFlatLeafCos = 0.99996;

/// The normals of one leaf being processed, then handed to a NormalRecorder.
struct LeafNormals {
  std::array<openvdb::Vec3f, 512> normal;
  std::bitset<512> set;
  void clear() { set.reset(); }
  void record(openvdb::Index idx, const Vec3& n) {
    normal[idx] = openvdb::Vec3f(float(n.x), float(n.y), float(n.z));
    set.set(idx);
  }
};

/// Thread-safe collector: each thread keeps its own leaves and tiles; grid() joins them.
class NormalRecorder {
 public:
  /// Keep @a n, the normals of the leaf at @a origin (nothing if none was recorded).
  void add(const openvdb::Coord& origin, const LeafNormals& n) {
    if (n.set.none()) return;
    openvdb::Vec3d mean(0.0);
    for (size_t i = 0; i < 512; ++i)
      if (n.set[i]) mean += openvdb::Vec3d(n.normal[i]);
    const double len = mean.length();
    Local& l = locals_.local();
    bool flat = len > 0;
    if (flat) {
      mean /= len;
      for (size_t i = 0; i < 512 && flat; ++i)
        if (n.set[i]) flat = mean.dot(openvdb::Vec3d(n.normal[i])) >= kFlatLeafCos;
    }
    if (flat) {
      l.tiles.emplace_back(origin, openvdb::Vec3f(mean));
      return;
    }
    auto leaf = std::make_unique<openvdb::Vec3STree::LeafNodeType>(origin, openvdb::Vec3f(0.f));
    for (openvdb::Index i = 0; i < 512; ++i)
      if (n.set[i]) leaf->setValueOn(i, n.normal[i]);
    l.leaves.push_back(std::move(leaf));
  }

  /// All recorded normals as a grid named "normals" with @a transform: unit vectors, active
  /// where recorded (leaf-sized tiles for flat leaves).
  openvdb::Vec3SGrid::Ptr grid(const openvdb::math::Transform& transform) {
    auto g = openvdb::Vec3SGrid::create(openvdb::Vec3f(0.f));
    g->setTransform(transform.copy());
    g->setName("normals");
    for (Local& l : locals_) {
      for (auto& leaf : l.leaves) g->tree().addLeaf(leaf.release());
      for (const auto& [origin, value] : l.tiles) g->tree().addTile(1, origin, value, true);
      l.leaves.clear();
      l.tiles.clear();
    }
    return g;
  }

 private:
  struct Local {
    std::vector<std::unique_ptr<openvdb::Vec3STree::LeafNodeType>> leaves;
    std::vector<std::pair<openvdb::Coord, openvdb::Vec3f>> tiles;
  };
  tbb::enumerable_thread_specific<Local> locals_;
};

}  // namespace nuoffset::kernel
