#include "nuoffset/io/write_png.h"

#include <png.h>

#include <cstdio>
#include <memory>
#include <vector>

#include "nuoffset/atomic_file.h"
#include "nuoffset/errors.h"

namespace nuoffset {

namespace {
void writeFile(const std::string& tmp, const std::string& path, const RgbImage& img,
               const std::map<std::string, std::string>& text) {
  std::unique_ptr<FILE, int (*)(FILE*)> fp(std::fopen(tmp.c_str(), "wb"), &std::fclose);
  if (!fp) throw IoError(path + ": cannot create PNG file");
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) {
    png_destroy_write_struct(&png, &info);
    throw IoError(path + ": libpng could not start");
  }
  // libpng reports errors by longjmp; nothing with a destructor is created past this point.
  std::vector<png_bytep> rows(size_t(img.height));
  std::vector<png_text> chunks;
  for (const auto& [k, v] : text) {
    png_text t{};
    t.compression = PNG_TEXT_COMPRESSION_NONE;
    t.key = const_cast<char*>(k.c_str());
    t.text = const_cast<char*>(v.c_str());
    chunks.push_back(t);
  }
  for (int y = 0; y < img.height; ++y)
    rows[size_t(y)] = const_cast<png_bytep>(&img.pixels[size_t(y) * img.width * 3]);
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw IoError(path + ": PNG encoding failed");
  }
  png_init_io(png, fp.get());
  png_set_IHDR(png, info, png_uint_32(img.width), png_uint_32(img.height), 8, PNG_COLOR_TYPE_RGB,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  if (!chunks.empty()) png_set_text(png, info, chunks.data(), int(chunks.size()));
  png_write_info(png, info);
  png_write_image(png, rows.data());
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  if (std::fflush(fp.get()) != 0) throw IoError(path + ": write failed");
}
}  // namespace

void writePng(const std::string& path, const RgbImage& image,
              const std::map<std::string, std::string>& text) {
  if (image.width <= 0 || image.height <= 0) throw IoError(path + ": empty image");
  writeAtomically(path, [&](const std::string& tmp) { writeFile(tmp, path, image, text); });
}

}  // namespace nuoffset
