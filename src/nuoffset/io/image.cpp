#include "nuoffset/io/image.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <map>

namespace nuoffset {

namespace {

// 5 x 7 glyphs, one string of 35 characters per glyph ('#' = ink), rows top to bottom.
const std::map<char, const char*>& font() {
  static const std::map<char, const char*> f = {
      {'A', ".###.#...##...#######...##...##...#"}, {'B', "####.#...#####.#...##...##...#####."},
      {'C', ".###.#...##....#....#....#...#.###."}, {'D', "####.#...##...##...##...##...#####."},
      {'E', "######....####.#....#....#....#####"}, {'F', "######....####.#....#....#....#...."},
      {'G', ".###.#...##....#.####...##...#.####"}, {'H', "#...##...#######...##...##...##...#"},
      {'I', ".###...#....#....#....#....#...###."}, {'J', "..###...#....#....#....##..#..##..."},
      {'K', "#...##..#.#.#..##...#.#..#..#.#...#"}, {'L', "#....#....#....#....#....#....#####"},
      {'M', "#...###.###.#.##...##...##...##...#"}, {'N', "#...###..##.#.##..###...##...##...#"},
      {'O', ".###.#...##...##...##...##...#.###."}, {'P', "####.#...##...#####.#....#....#...."},
      {'Q', ".###.#...##...##...##.#.##..#..##.#"}, {'R', "####.#...##...#####.#.#..#..#.#...#"},
      {'S', ".####.....#.....###.....#....#####."}, {'T', "#####..#....#....#....#....#....#.."},
      {'U', "#...##...##...##...##...##...#.###."}, {'V', "#...##...##...##...##...#.#.#...#.."},
      {'W', "#...##...##...##.#.##.#.##.#.#.#.#."}, {'X', "#...##...#.#.#...#...#.#.#...##...#"},
      {'Y', "#...##...#.#.#...#....#....#....#.."}, {'Z', "#####....#...#...#...#...#....#####"},
      {'0', ".###.#...##..###.#.###..##...#.###."}, {'1', "..#...##....#....#....#....#...###."},
      {'2', ".###.#...#....#...#...#...#...#####"}, {'3', "#####...#...#.....#.....##...#.###."},
      {'4', "...#...##..#.#.#..#.#####...#....#."}, {'5', "######....####.....#....##...#.###."},
      {'6', "..##..#...#....####.#...##...#.###."}, {'7', "#####....#...#...#...#....#....#..."},
      {'8', ".###.#...##...#.###.#...##...#.###."}, {'9', ".###.#...##...#.####....#...#..##.."},
      {'.', "..........................##...##.."}, {'-', "...............###................."},
      {'+', ".......#....#..#####..#....#......."}, {'(', "...#...#...#....#....#.....#.....#."},
      {')', ".#.....#.....#....#....#...#...#..."}, {':', "......##...##........##...##......."},
      {'/', ".........#...#...#...#...#........."}, {'%', "##...##..#...#...#...#...#..##...##"},
      {'_', "..............................#####"}, {',', ".....................##...##...#..."},
      {'=', "..........#####.....#####.........."}, {'?', ".###.#...#....#...#...#.......#...."},
      {'@', ".###.#...#....#.##.##.#.##.#.#.###."}, {'*', ".......#.#.#.#..###..#.#.#.#......."},
      {'>', ".#.....#.....#.....#...#...#...#..."}, {'<', "...#...#...#...#.....#.....#.....#."},
      {'|', "..#....#....#....#....#....#....#.."}, {';', ".....##...##.........##...##...#..."},
      {' ', "..................................."}};
  return f;
}

const char* glyph(char ch) {
  const char up = char(std::toupper(static_cast<unsigned char>(ch)));
  auto it = font().find(up);
  return it != font().end() ? it->second : font().at('?');
}

Rgb lerp(const Rgb& a, const Rgb& b, double t) {
  return {uint8_t(std::lround(a[0] + (b[0] - a[0]) * t)),
          uint8_t(std::lround(a[1] + (b[1] - a[1]) * t)),
          uint8_t(std::lround(a[2] + (b[2] - a[2]) * t))};
}

Rgb ramp(const std::vector<Rgb>& stops, double t) {
  t = std::clamp(t, 0.0, 1.0) * double(stops.size() - 1);
  const size_t i = std::min(size_t(t), stops.size() - 2);
  return lerp(stops[i], stops[i + 1], t - double(i));
}

}  // namespace

RgbImage::RgbImage(int w, int h, Rgb fill) : width(w), height(h), pixels(size_t(w) * h * 3) {
  for (size_t i = 0; i < pixels.size(); i += 3)
    pixels[i] = fill[0], pixels[i + 1] = fill[1], pixels[i + 2] = fill[2];
}

void RgbImage::set(int x, int y, Rgb c) {
  if (x < 0 || y < 0 || x >= width || y >= height) return;
  uint8_t* p = &pixels[(size_t(y) * width + x) * 3];
  p[0] = c[0], p[1] = c[1], p[2] = c[2];
}

Rgb RgbImage::get(int x, int y) const {
  const uint8_t* p = &pixels[(size_t(y) * width + x) * 3];
  return {p[0], p[1], p[2]};
}

void RgbImage::fillRect(int x0, int y0, int x1, int y1, Rgb c) {
  for (int y = std::max(0, y0); y <= std::min(height - 1, y1); ++y)
    for (int x = std::max(0, x0); x <= std::min(width - 1, x1); ++x) set(x, y, c);
}

void RgbImage::strokeRect(int x0, int y0, int x1, int y1, Rgb c) {
  line(x0, y0, x1, y0, c);
  line(x1, y0, x1, y1, c);
  line(x1, y1, x0, y1, c);
  line(x0, y1, x0, y0, c);
}

void RgbImage::line(int x0, int y0, int x1, int y1, Rgb c) {
  const int dx = std::abs(x1 - x0), dy = -std::abs(y1 - y0);
  const int sx = x0 < x1 ? 1 : -1, sy = y0 < y1 ? 1 : -1;
  int err = dx + dy;
  for (;;) {
    set(x0, y0, c);
    if (x0 == x1 && y0 == y1) return;
    const int e2 = 2 * err;
    if (e2 >= dy) err += dy, x0 += sx;
    if (e2 <= dx) err += dx, y0 += sy;
  }
}

void RgbImage::text(int x, int y, const std::string& s, Rgb c, int scale) {
  for (char ch : s) {
    const char* g = glyph(ch);
    for (int r = 0; r < 7; ++r)
      for (int col = 0; col < 5; ++col)
        if (g[r * 5 + col] == '#')
          fillRect(x + col * scale, y + r * scale, x + (col + 1) * scale - 1,
                   y + (r + 1) * scale - 1, c);
    x += 6 * scale;
  }
}

int RgbImage::textWidth(const std::string& s, int scale) {
  return s.empty() ? 0 : int(s.size()) * 6 * scale - scale;
}

Rgb divergingColour(double t) {
  static const std::vector<Rgb> stops = {
      {33, 102, 172}, {103, 169, 207}, {247, 247, 247}, {239, 138, 98}, {178, 24, 43}};
  return ramp(stops, 0.5 * (std::clamp(t, -1.0, 1.0) + 1));
}

Rgb sequentialColour(double t) {
  static const std::vector<Rgb> stops = {
      {68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}};
  return ramp(stops, t);
}

}  // namespace nuoffset
