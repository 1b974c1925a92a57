#include "nuoffset/io/write_vdb.h"

#include <openvdb/io/File.h>

#include "nuoffset/errors.h"
#include "nuoffset/io/atomic_file.h"

namespace nuoffset {

openvdb::FloatGrid::Ptr scaledCopy(const openvdb::FloatGrid& g, double scale) {
  openvdb::FloatGrid::Ptr copy = g.deepCopy();
  const float s = float(scale);
  for (auto it = copy->tree().beginValueAll(); it; ++it) it.setValue(*it * s);
  copy->tree().root().setBackground(g.background() * s, false);
  openvdb::math::Transform::Ptr xf = g.transform().copy();
  xf->postScale(scale);
  copy->setTransform(xf);
  return copy;
}

void writeVdb(const std::string& path, const std::vector<openvdb::FloatGrid::ConstPtr>& grids,
              const std::map<std::string, std::string>& metadata, double scale) {
  initializeOpenVdb();
  openvdb::GridPtrVec out;
  openvdb::MetaMap fileMeta;
  for (const auto& [k, v] : metadata) fileMeta.insertMeta(k, openvdb::StringMetadata(v));
  for (const auto& g : grids) {
    if (!g) continue;
    openvdb::FloatGrid::Ptr copy;
    if (scale != 1.0) {
      copy = scaledCopy(*g, scale);
    } else {
      copy = openvdb::ConstPtrCast<openvdb::FloatGrid>(g)->copy();  // shares the tree
    }
    for (const auto& [k, v] : metadata) copy->insertMeta(k, openvdb::StringMetadata(v));
    out.push_back(copy);
  }
  writeAtomically(path, [&](const std::string& tmp) {
    try {
      openvdb::io::File file(tmp);
      file.setCompression(openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK);
      file.write(out, fileMeta);
      file.close();
    } catch (const openvdb::Exception& e) {
      throw IoError(path + ": cannot write VDB file: " + e.what());
    }
  });
}

}  // namespace nuoffset
