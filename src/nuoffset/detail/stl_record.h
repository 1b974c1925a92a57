/// @file stl_record.h
/// @brief (internal) Binary STL's 80-byte header and 50-byte triangle records, shared by the
/// whole-mesh writer and the stream.
#pragma once

#include <algorithm>
#include <cstring>
#include <string>

#include "nuoffset/geometry.h"

namespace nuoffset::detail {

/// The 80 header bytes for @a header: never starting with "solid", which some readers take
/// for an ASCII file.
inline void stlHeader(const std::string& header, char out[80]) {
  std::memset(out, 0, 80);
  const std::string h = header.rfind("solid", 0) == 0 ? "binary " + header : header;
  std::memcpy(out, h.data(), std::min<size_t>(h.size(), 80));
}

/// The 50-byte record of triangle (@a a, @a b, @a c) (file units): its unit normal and
/// corners as float, no attribute.
inline void stlRecord(const Vec3& a, const Vec3& b, const Vec3& c, char out[50]) {
  const Vec3 nrm = normalize(cross(b - a, c - a));
  const float rec[12] = {float(nrm.x), float(nrm.y), float(nrm.z), float(a.x),
                         float(a.y),   float(a.z),   float(b.x),   float(b.y),
                         float(b.z),   float(c.x),   float(c.y),   float(c.z)};
  std::memcpy(out, rec, 48);
  out[48] = out[49] = 0;
}

}  // namespace nuoffset::detail
