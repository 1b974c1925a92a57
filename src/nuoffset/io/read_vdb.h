/// @file read_vdb.h
/// @brief Reading a level set back from a `.vdb` file written by this tool (or any other).
#pragma once

#include <map>
#include <string>

#include "nuoffset/volume/level_set.h"

namespace nuoffset {

/// A float level set read from a `.vdb` file, with the file's and the grid's string metadata.
struct VdbLevelSet {
  openvdb::FloatGrid::Ptr grid;
  std::map<std::string, std::string> metadata;
};

/// Read the float grid named @a gridName from @a path; when the file has no grid of that name
/// but exactly one float level set, that one. Throws BadInput (not a VDB file, no such grid,
/// not a float level set with uniform voxels) or IoError, naming the file.
VdbLevelSet readVdbLevelSet(const std::string& path, const std::string& gridName);

}  // namespace nuoffset
