#include "nuoffset/io/write_vdb.h"

#include <openvdb/io/File.h>

#include <cctype>
#include <cstdio>
#include <fstream>
#include <vector>

#include "nuoffset/atomic_file.h"
#include "nuoffset/errors.h"

namespace nuoffset {

namespace {
/// OpenVDB writes a random UUID into every file header (36 characters at byte 21 for the
/// file versions this library writes). Replace it by one derived from the rest of the file
/// (two FNV-1a hashes), so that the same grids give byte-identical files. OpenVDB only uses
/// the UUID to tell files apart, which a content hash does as well.
void makeUuidDeterministic(const std::string& tmp, const std::string& path) {
  std::fstream f(tmp, std::ios::in | std::ios::out | std::ios::binary);
  char head[57];
  if (!f.read(head, sizeof head)) return;
  auto isHex = [](char c) { return std::isxdigit(static_cast<unsigned char>(c)) != 0; };
  for (int i = 0; i < 36; ++i) {
    const char c = head[21 + i];
    if ((i == 8 || i == 13 || i == 18 || i == 23) ? c != '-' : !isHex(c)) return;  // unknown
  }
  uint64_t h1 = 1469598103934665603ull, h2 = 1099511628211ull * 31;
  std::vector<char> buf(1 << 20);
  while (f.read(buf.data(), std::streamsize(buf.size())) || f.gcount() > 0) {
    for (std::streamsize i = 0; i < f.gcount(); ++i) {
      h1 = (h1 ^ uint8_t(buf[size_t(i)])) * 1099511628211ull;
      h2 = (h2 ^ uint8_t(buf[size_t(i)])) * 0x100000001b3ull + 0x9e3779b97f4a7c15ull;
    }
  }
  f.clear();
  char uuid[37];
  std::snprintf(uuid, sizeof uuid, "%08x-%04x-4%03x-%04x-%012llx", unsigned(h1 >> 32),
                unsigned(h1 >> 16) & 0xffffu, unsigned(h1) & 0xfffu,
                (unsigned(h2 >> 48) & 0x3fffu) | 0x8000u,
                static_cast<unsigned long long>(h2 & 0xffffffffffffull));
  f.seekp(21);
  f.write(uuid, 36);
  if (!f) throw IoError(path + ": cannot finish the VDB header");
}
}  // namespace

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
    makeUuidDeterministic(tmp, path);
  });
}

}  // namespace nuoffset
