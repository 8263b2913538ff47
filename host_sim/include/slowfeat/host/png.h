// PNG files (libpng) for frames and figures: 8-bit RGB, HWC rows top to bottom.
// Writes are atomic (temporary file + rename); errors are std::runtime_error naming the path.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace sf {
namespace host {

struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> pixels;  // height * width * 3, HWC
};

void write_png_rgb(const std::string& path, const uint8_t* pixels, int width, int height);
inline void write_png_rgb(const std::string& path, const RgbImage& image) {
  write_png_rgb(path, image.pixels.data(), image.width, image.height);
}
// Reads an 8-bit RGB or RGBA PNG (alpha dropped); other formats are rejected.
RgbImage read_png_rgb(const std::string& path);

// Nearest-neighbour enlargement by an integer factor (so people can see 64x64 frames).
RgbImage upscale(const uint8_t* pixels, int width, int height, int factor);

}  // namespace host
}  // namespace sf
