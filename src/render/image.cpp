#include "berm_sim/render/image.h"

#include <png.h>
#include <unistd.h>

#include <cstdio>
#include <string>

#include "berm_sim/assets/asset_error.h"

namespace berm_sim {

void writePng(const std::string& file, const Image& img) {
  if (img.width <= 0 || img.height <= 0 || img.rgba.size() != 4u * img.width * img.height)
    throw AssetError(file, "", "not a whole image");
  const std::string tmp = file + ".tmp." + std::to_string(::getpid());
  FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw AssetError(file, "", "cannot create '" + tmp + "'");
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    std::fclose(f);
    std::remove(tmp.c_str());
    throw AssetError(file, "", "libpng could not write the image");
  }
  png_init_io(png, f);
  png_set_IHDR(png, info, static_cast<png_uint_32>(img.width), static_cast<png_uint_32>(img.height), 8,
               PNG_COLOR_TYPE_RGB_ALPHA, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_compression_level(png, 3);
  png_write_info(png, info);
  for (int y = 0; y < img.height; ++y)
    png_write_row(png, const_cast<png_bytep>(img.at(0, y)));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  const bool ok = std::fflush(f) == 0;
  if (std::fclose(f) != 0 || !ok || std::rename(tmp.c_str(), file.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw AssetError(file, "", "cannot write or rename the PNG");
  }
}

}  // namespace berm_sim
