/// @file mesh_parsing.h
/// @brief (internal, mesh/) Small pieces the mesh-file readers share.
#pragma once

#include <cstdint>
#include <cstdlib>
#include <functional>
#include <string>
#include <vector>

#include "nuoffset/mesh/triangle_mesh.h"

namespace nuoffset::detail {

/// Add polygon @a idx (0-based vertex indices) to @a m as a triangle fan from its first
/// vertex. \pre idx.size() >= 3.
inline void addFan(TriangleMesh& m, const std::vector<uint32_t>& idx) {
  for (size_t k = 2; k < idx.size(); ++k) m.triangles.push_back({idx[0], idx[k - 1], idx[k]});
}

/// The number @a tok spells (the whole token; NaN and Inf are accepted and refused later by
/// validation, with the count). Calls @a fail (which throws) otherwise.
inline double parseNumber(const std::string& tok,
                          const std::function<void(const std::string&)>& fail) {
  char* end = nullptr;
  const double v = std::strtod(tok.c_str(), &end);
  if (tok.empty() || end != tok.c_str() + tok.size())
    fail("'" + tok.substr(0, 30) + "' is not a number");
  return v;
}

}  // namespace nuoffset::detail
