/// @file write_vdb.h
/// @brief `.vdb` output for Houdini / Blender: named grids with metadata, written atomically.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "nuoffset/volume/level_set.h"

namespace nuoffset {

/// Write @a grids to @a path. Each grid keeps its name and class; @a metadata is attached to
/// the file and to every grid (string values). If @a scale != 1, positions and distance values
/// are converted by that factor (profile unit -> mesh unit) on copies; the inputs are untouched.
void writeVdb(const std::string& path, const std::vector<openvdb::FloatGrid::ConstPtr>& grids,
              const std::map<std::string, std::string>& metadata, double scale = 1.0);

/// A deep copy of @a grid with positions and values multiplied by @a scale (unit
/// conversion of a distance field).
openvdb::FloatGrid::Ptr scaledCopy(const openvdb::FloatGrid& grid, double scale);

}  // namespace nuoffset
