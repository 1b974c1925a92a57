/// @file image.h
/// @brief A small RGB raster with the drawing the accuracy maps need: rectangles, lines,
/// colour maps and a built-in 5 x 7 pixel font (upper case, digits, punctuation).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace nuoffset {

using Rgb = std::array<uint8_t, 3>;

/// An 8-bit RGB image, row-major from the top-left pixel.
struct RgbImage {
  int width = 0, height = 0;
  std::vector<uint8_t> pixels;  ///< 3 bytes per pixel

  RgbImage() = default;
  RgbImage(int w, int h, Rgb fill);
  void set(int x, int y, Rgb c);  ///< ignored outside the image
  Rgb get(int x, int y) const;
  void fillRect(int x0, int y0, int x1, int y1, Rgb c);  ///< inclusive corners
  void strokeRect(int x0, int y0, int x1, int y1, Rgb c);
  void line(int x0, int y0, int x1, int y1, Rgb c);
  /// Draw @a text with its top-left corner at (x, y), each font pixel @a scale pixels wide.
  /// Lower case is drawn as upper case; characters the font lacks as '?'.
  void text(int x, int y, const std::string& text, Rgb c, int scale = 1);
  /// Width in pixels of @a text drawn at @a scale.
  static int textWidth(const std::string& text, int scale = 1);
};

/// Diverging map for signed values: blue (-1) through white (0) to red (+1); t is clamped.
Rgb divergingColour(double t);
/// Sequential map for values in [0, 1]: dark blue through green to yellow (viridis-like).
Rgb sequentialColour(double t);

}  // namespace nuoffset
