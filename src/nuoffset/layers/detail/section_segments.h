/// @file section_segments.h
/// @brief (Private.) The pieces of a level set's horizontal section by marching squares, as
/// sliceLevelSet makes and links them: kept apart so that a tiled slicer can gather them tile
/// by tile and link them as one grid's.
#pragma once

#include <cstdint>
#include <vector>

#include "nuoffset/layers/contour.h"
#include "nuoffset/volume/level_set.h"

namespace nuoffset::detail {

/// One cell's piece of a contour: it enters the cell across edge @a from, at @a at (world
/// units), and leaves across edge @a to. Edge keys: the horizontal edge (x, y)-(x+1, y) is
/// (x, y, 0), the vertical edge (x, y)-(x, y+1) is (x, y, 1), packed into 64 bits.
struct SectionSegment {
  uint64_t from = 0, to = 0;
  Point2 at;
};

/// The crossing of a tile's top or right seam edge as the tile's own cell computed it.
struct SeamCrossing {
  uint64_t key = 0;
  Point2 at;
};

/// Whether @a c lies within @a cells in x and y (a tile's columns; z is not looked at).
inline bool inColumns(const openvdb::CoordBBox& cells, const openvdb::Coord& c) {
  return c.x() >= cells.min().x() && c.x() <= cells.max().x() && c.y() >= cells.min().y() &&
         c.y() <= cells.max().y();
}

/// Append to @a out the segments of @a grid's zero contour (negative inside) in the plane at
/// index height @a zi, over every cell of the leaf footprints (x, y) holding voxel row
/// floor(zi) or the next; with @a cells, only the footprints whose origin lies in @a cells'
/// x, y range (a leaf-aligned tile). A crossing shared by two cells is placed as the first of
/// them in footprint order computes it (the lower or left cell: edges are interpolated from
/// their own ends, so the two can differ in the last bit). With @a seam, the crossings of
/// @a cells' top and right seam edges (those the next tiles up and right share, where this
/// tile's cells come first) are appended to it.
void appendSectionSegments(const openvdb::FloatGrid& grid, double zi,
                           const openvdb::CoordBBox* cells, std::vector<SectionSegment>& out,
                           std::vector<SeamCrossing>* seam = nullptr);

/// Link @a segments (of one plane, from one grid or from all its tiles) into closed loops as
/// sliceLevelSet returns them: each loop starts at its smallest edge key, loops in order of
/// those keys, loops of fewer than 3 points dropped. A crossing in @a seam replaces the
/// point of the segment that starts at its edge. Sorts @a segments.
std::vector<Contour> linkSectionSegments(std::vector<SectionSegment>& segments,
                                         const std::vector<SeamCrossing>& seam = {});

}  // namespace nuoffset::detail
