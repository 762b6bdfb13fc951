// An 8-bit RGBA image (top row first) and PNG output (libpng).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace berm_sim {

struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgba;  // width * height * 4, row 0 at the top
  /// Pixel (x, y), x to the right, y down from the top-left corner.
  const std::uint8_t* at(int x, int y) const { return &rgba[4 * (static_cast<std::size_t>(y) * width + x)]; }
};

/// Writes `img` as an 8-bit RGBA PNG, atomically (a temporary file renamed
/// into place). Throws AssetError(file) when it cannot be written.
void writePng(const std::string& file, const Image& img);

}  // namespace berm_sim
