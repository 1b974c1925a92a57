// Shared body of the mesh-parser fuzz targets: the bytes become a file with the given
// extension (the readers take paths), then read and validate. Only the library's typed
// errors may come out; anything else (a crash, a sanitizer report, another exception) is a
// finding.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <string>

#include "nuoffset/errors.h"
#include "nuoffset/mesh/read_mesh.h"
#include "nuoffset/mesh/validate_mesh.h"

inline int fuzzMesh(const uint8_t* data, size_t size, const char* ext) {
  static const std::string path = "/tmp/nuoffset_fuzz_" + std::to_string(::getpid()) + "." + ext;
  if (FILE* f = std::fopen(path.c_str(), "wb")) {
    std::fwrite(data, 1, size, f);
    std::fclose(f);
  }
  try {
    const nuoffset::TriangleMesh m = nuoffset::readMesh(path);
    nuoffset::ValidateOptions o;
    o.countSelfIntersections = m.triangles.size() < 2000;
    (void)nuoffset::validateMesh(m, path, o);
  } catch (const nuoffset::BadInput&) {
  } catch (const nuoffset::IoError&) {
  }
  return 0;
}
