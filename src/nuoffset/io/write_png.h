/// @file write_png.h
/// @brief PNG output (libpng), written atomically.
#pragma once

#include <map>
#include <string>

#include "nuoffset/io/image.h"

namespace nuoffset {

/// Write @a image as an 8-bit RGB PNG with @a text as tEXt chunks (e.g. "Title",
/// "Software"). Throws IoError; no partial file is left behind.
void writePng(const std::string& path, const RgbImage& image,
              const std::map<std::string, std::string>& text = {});

}  // namespace nuoffset
