/// @file column_parity.h
/// @brief (internal, volume/) Inside or outside a closed mesh by ray parity along +z, for the
/// lattice columns of a box: the voxelizer's sign, which stays right where a tile cuts the part
/// (DESIGN section 7). No OpenVDB.
#pragma once

#include <cstdint>
#include <vector>

#include "nuoffset/mesh/triangle_mesh.h"

namespace nuoffset::kernel {

/// The z (index space, voxel units) at which a closed mesh crosses each lattice column
/// (x, y) of a box of columns, sorted per column. A lattice point (x, y, z) is inside the mesh
/// when an odd number of the column's crossings lie above z.
///
/// The index space is the voxelizer's: (p.x / dx, p.y / dx, (p.z - zOffset) / dx), voxel
/// centres at integer coordinates. Which triangles a column crosses is decided exactly: the
/// projected vertices are rounded to 2^-20 voxel and the edge tests are done in 128-bit
/// integers, with a column that passes exactly through an edge or vertex moved by a symbolic
/// perturbation (ε, ε·δ). So every column meets a closed surface an even number of times, a
/// column through a shared edge counts one of its two triangles, and the result does not
/// depend on which other triangles or columns are computed.
class ColumnParity {
 public:
  /// Columns x in [x0, x1], y in [y0, y1] (voxel indices, inclusive), from every triangle of
  /// @a mesh (world units) whose projection reaches them. Parallel over triangles.
  /// \pre @a mesh is closed; coordinates are within 2^32 voxels of the origin.
  ColumnParity(const TriangleMesh& mesh, double voxelSize, double zOffset, int64_t x0, int64_t y0,
               int64_t x1, int64_t y1);

  /// True when the lattice point (x, y, z) is inside: an odd number of crossings of column
  /// (x, y) lie strictly above @a z (index space). \pre (x, y) is one of the box's columns.
  bool inside(int64_t x, int64_t y, double z) const {
    const size_t c = size_t(y - y0_) * size_t(nx_) + size_t(x - x0_);
    const double* b = z_.data() + start_[c];
    const double* e = z_.data() + start_[c + 1];
    size_t above = 0;
    for (const double* p = e; p != b && *(p - 1) > z; --p) ++above;
    return above & 1;
  }
  /// Crossings stored (all columns).
  size_t crossings() const { return z_.size(); }

 private:
  int64_t x0_, y0_, nx_, ny_;
  std::vector<uint64_t> start_;  ///< column c's crossings: z_[start_[c], start_[c + 1])
  std::vector<double> z_;
};

}  // namespace nuoffset::kernel
