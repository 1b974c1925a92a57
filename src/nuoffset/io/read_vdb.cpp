#include "nuoffset/io/read_vdb.h"

#include <openvdb/io/File.h>

#include <fstream>

#include "nuoffset/errors.h"

namespace nuoffset {

namespace {
void collect(const openvdb::MetaMap& meta, std::map<std::string, std::string>& out) {
  for (auto it = meta.beginMeta(); it != meta.endMeta(); ++it)
    if (it->second && it->second->typeName() == openvdb::StringMetadata::staticTypeName())
      out[it->first] = it->second->str();
}
}  // namespace

VdbLevelSet readVdbLevelSet(const std::string& path, const std::string& gridName) {
  initializeOpenVdb();
  if (!std::ifstream(path)) throw BadInput(path + ": cannot open the file");
  VdbLevelSet r;
  try {
    openvdb::io::File file(path);
    file.open(false);
    collect(*file.getMetadata(), r.metadata);
    openvdb::GridBase::Ptr base;
    if (file.hasGrid(gridName)) {
      base = file.readGrid(gridName);
    } else {
      openvdb::GridPtrVecPtr all = file.getGrids();
      int levelSets = 0;
      for (const auto& g : *all)
        if (g->getGridClass() == openvdb::GRID_LEVEL_SET && g->isType<openvdb::FloatGrid>())
          ++levelSets, base = g;
      if (levelSets != 1)
        throw BadInput(path + ": no grid named '" + gridName + "' and " +
                       (levelSets ? "several" : "no") + " float level sets to choose from");
    }
    file.close();
    r.grid = openvdb::GridBase::grid<openvdb::FloatGrid>(base);
    if (!r.grid) throw BadInput(path + ": grid '" + base->getName() + "' is not a float grid");
    collect(*r.grid, r.metadata);
  } catch (const openvdb::Exception& e) {
    throw BadInput(path + ": not a readable VDB file (" + e.what() + ")");
  }
  if (!r.grid->hasUniformVoxels() || !r.grid->transform().isLinear())
    throw BadInput(path + ": grid '" + r.grid->getName() + "' needs uniform voxels");
  if (r.grid->activeVoxelCount() == 0)
    throw BadInput(path + ": grid '" + r.grid->getName() + "' is empty");
  return r;
}

}  // namespace nuoffset
