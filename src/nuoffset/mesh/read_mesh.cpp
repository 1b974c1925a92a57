// The mesh-file dispatcher: one reader per format (read_stl, read_ply, read_obj, read_off).
#include "nuoffset/mesh/read_mesh.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>

#include "nuoffset/errors.h"
#include "nuoffset/mesh/read_obj.h"
#include "nuoffset/mesh/read_off.h"
#include "nuoffset/mesh/read_ply.h"
#include "nuoffset/mesh/read_stl.h"

namespace nuoffset {

namespace fs = std::filesystem;

namespace {

std::string lowerExt(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  return e;
}

}  // namespace

TriangleMesh readMesh(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw BadInput(path + ": no such file");
  if (fs::is_directory(path, ec)) throw BadInput(path + ": is a directory, not a mesh file");
  const uintmax_t size = fs::file_size(path, ec);
  if (ec) throw BadInput(path + ": cannot read file size: " + ec.message());
  if (size == 0) throw BadInput(path + ": file is empty");
  {
    std::ifstream probe(path, std::ios::binary);
    if (!probe) throw BadInput(path + ": cannot open for reading");
  }
  const std::string ext = lowerExt(path);
  TriangleMesh mesh;
  if (ext == ".stl") {
    mesh = readStl(path, size);
  } else if (ext == ".ply") {
    mesh = readPly(path, size);
  } else if (ext == ".obj") {
    mesh = readObj(path);
  } else if (ext == ".off") {
    mesh = readOff(path);
  } else {
    throw BadInput(path + ": unsupported mesh format '" + ext + "' (use .stl, .obj, .ply or .off)");
  }
  if (mesh.triangles.empty()) throw BadInput(path + ": the file holds no triangles");
  weldExactDuplicates(mesh);
  return mesh;
}
}  // namespace nuoffset
