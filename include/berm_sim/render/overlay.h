// Text and a colour bar drawn onto rendered frames (FreeType, the DejaVu
// Sans font of Debian's fonts-dejavu-core).
#pragma once

#include <memory>
#include <string>

#include "berm_sim/core/math.h"
#include "berm_sim/render/image.h"

namespace berm_sim {

class TextOverlay {
 public:
  /// Loads `font_file` (empty: /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf)
  /// at `pixel_height`. Throws RenderError when the font cannot be loaded.
  explicit TextOverlay(int pixel_height = 20, const std::string& font_file = "");
  ~TextOverlay();
  TextOverlay(const TextOverlay&) = delete;
  TextOverlay& operator=(const TextOverlay&) = delete;

  /// Draws `text` (ASCII) with its baseline at y, starting at x, blending
  /// the glyphs' coverage with `colour` (RGB in [0, 1]).
  void draw(Image& img, int x, int y, const std::string& text, const Vec3& colour) const;
  /// The advance width of `text` in pixels.
  int width(const std::string& text) const;
  int pixelHeight() const { return px_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> d_;
  int px_;
};

/// A vertical colour bar of colourRamp() at (x, y) (top-left), w x h pixels,
/// labelled with lo and hi and a title above it.
void drawColourBar(Image& img, const TextOverlay& font, int x, int y, int w, int h, const std::string& title,
                   const std::string& lo, const std::string& hi);

/// A filled rectangle blended with `alpha` (a dark panel behind text).
void fillRect(Image& img, int x, int y, int w, int h, const Vec3& colour, double alpha);

}  // namespace berm_sim
