#include "berm_sim/render/overlay.h"

#include <ft2build.h>
#include FT_FREETYPE_H

#include <algorithm>
#include <cmath>

#include "berm_sim/render/renderer.h"

namespace berm_sim {

namespace {

void blend(Image& img, int x, int y, const Vec3& c, double a) {
  if (x < 0 || y < 0 || x >= img.width || y >= img.height || a <= 0.0) return;
  std::uint8_t* p = &img.rgba[4 * (static_cast<std::size_t>(y) * img.width + x)];
  for (int k = 0; k < 3; ++k)
    p[k] = static_cast<std::uint8_t>(std::lround((1.0 - a) * p[k] + a * 255.0 * std::min(1.0, std::max(0.0, c[k]))));
}

}  // namespace

struct TextOverlay::Impl {
  FT_Library lib = nullptr;
  FT_Face face = nullptr;
};

TextOverlay::TextOverlay(int pixel_height, const std::string& font_file) : d_(std::make_unique<Impl>()), px_(pixel_height) {
  const std::string file = font_file.empty() ? "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf" : font_file;
  if (pixel_height < 6 || pixel_height > 200) throw RenderError("overlay: the text height must be 6-200 pixels");
  if (FT_Init_FreeType(&d_->lib) != 0) throw RenderError("overlay: FreeType does not start");
  if (FT_New_Face(d_->lib, file.c_str(), 0, &d_->face) != 0) {
    FT_Done_FreeType(d_->lib);
    throw RenderError("overlay: cannot load the font '" + file + "' (Debian: fonts-dejavu-core)");
  }
  FT_Set_Pixel_Sizes(d_->face, 0, static_cast<FT_UInt>(pixel_height));
}

TextOverlay::~TextOverlay() {
  if (d_->face) FT_Done_Face(d_->face);
  if (d_->lib) FT_Done_FreeType(d_->lib);
}

void TextOverlay::draw(Image& img, int x, int y, const std::string& text, const Vec3& colour) const {
  FT_Face f = d_->face;
  int pen = x;
  for (unsigned char ch : text) {
    if (FT_Load_Char(f, ch, FT_LOAD_RENDER) != 0) continue;
    const FT_GlyphSlot g = f->glyph;
    const FT_Bitmap& b = g->bitmap;
    for (unsigned r = 0; r < b.rows; ++r)
      for (unsigned c = 0; c < b.width; ++c)
        blend(img, pen + g->bitmap_left + static_cast<int>(c), y - g->bitmap_top + static_cast<int>(r), colour,
              b.buffer[r * static_cast<unsigned>(b.pitch) + c] / 255.0);
    pen += static_cast<int>(g->advance.x >> 6);
  }
}

int TextOverlay::width(const std::string& text) const {
  int w = 0;
  for (unsigned char ch : text)
    if (FT_Load_Char(d_->face, ch, FT_LOAD_DEFAULT) == 0) w += static_cast<int>(d_->face->glyph->advance.x >> 6);
  return w;
}

void fillRect(Image& img, int x, int y, int w, int h, const Vec3& colour, double alpha) {
  for (int j = y; j < y + h; ++j)
    for (int i = x; i < x + w; ++i) blend(img, i, j, colour, alpha);
}

void drawColourBar(Image& img, const TextOverlay& font, int x, int y, int w, int h, const std::string& title,
                   const std::string& lo, const std::string& hi) {
  const int px = font.pixelHeight();
  const int pw = std::max(w + 12 + font.width(hi) + 8, font.width(title) + 12);
  x = std::min(x, img.width - pw);  // the panel stays inside the image
  fillRect(img, x - 6, y - px - 10, pw, h + px + 16, Vec3(0, 0, 0), 0.45);
  font.draw(img, x, y - 6, title, Vec3(1, 1, 1));
  for (int j = 0; j < h; ++j) {
    const Vec3 c = colourRamp(1.0 - static_cast<double>(j) / std::max(1, h - 1));
    for (int i = 0; i < w; ++i) blend(img, x + i, y + j, c, 1.0);
  }
  font.draw(img, x + w + 6, y + px * 3 / 4, hi, Vec3(1, 1, 1));
  font.draw(img, x + w + 6, y + h, lo, Vec3(1, 1, 1));
}

}  // namespace berm_sim
