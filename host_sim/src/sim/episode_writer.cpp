// Episode strips; see episode_writer.h.
#include "slowfeat/sim/episode_writer.h"

#include <algorithm>
#include <stdexcept>

#include "slowfeat/host/gif.h"

namespace sf {
namespace sim {

host::RgbImage tile_frames(const std::vector<Frame>& frames, int columns, int scale) {
  if (frames.empty()) throw std::invalid_argument("tile_frames: no frames");
  if (columns < 1 || scale < 1) throw std::invalid_argument("tile_frames: columns and scale must be >= 1");
  constexpr int kGap = 2;
  const int n = static_cast<int>(frames.size());
  const int cols = std::min(columns, n);
  const int rows = (n + cols - 1) / cols;
  const int tile = kFrameSize * scale;
  host::RgbImage out;
  out.width = cols * tile + (cols - 1) * kGap;
  out.height = rows * tile + (rows - 1) * kGap;
  out.pixels.assign(static_cast<size_t>(out.width) * static_cast<size_t>(out.height) * 3, 20);
  for (int i = 0; i < n; ++i) {
    const int x0 = (i % cols) * (tile + kGap), y0 = (i / cols) * (tile + kGap);
    const Frame& f = frames[static_cast<size_t>(i)];
    for (int y = 0; y < tile; ++y) {
      for (int x = 0; x < tile; ++x) {
        const uint8_t* s = f.data() + (static_cast<size_t>(y / scale) * kFrameSize + static_cast<size_t>(x / scale)) * 3;
        uint8_t* d = out.pixels.data() +
                     (static_cast<size_t>(y0 + y) * static_cast<size_t>(out.width) + static_cast<size_t>(x0 + x)) * 3;
        d[0] = s[0];
        d[1] = s[1];
        d[2] = s[2];
      }
    }
  }
  return out;
}

void write_episode_strip(const std::string& path, const std::vector<Frame>& frames, int columns,
                         int scale) {
  host::write_png_rgb(path, tile_frames(frames, columns, scale));
}

void write_episode_gif(const std::string& path, const std::vector<Frame>& frames, int scale,
                       int delay_centiseconds) {
  if (frames.empty()) throw std::invalid_argument("write_episode_gif: no frames");
  if (scale < 1) throw std::invalid_argument("write_episode_gif: scale must be >= 1");
  std::vector<host::RgbImage> big;
  big.reserve(frames.size());
  std::vector<const uint8_t*> pointers;
  for (const Frame& f : frames) {
    big.push_back(host::upscale(f.data(), kFrameSize, kFrameSize, scale));
    pointers.push_back(big.back().pixels.data());
  }
  std::vector<std::array<uint8_t, 3>> exact;
  for (Rgb c : {colours::kFloor, colours::kTable, colours::kObstacle, colours::kGoal,
                colours::kArm, colours::kTip}) {
    exact.push_back({c.r, c.g, c.b});
  }
  host::write_gif_rgb(path, pointers, kFrameSize * scale, kFrameSize * scale, delay_centiseconds, exact);
}

}  // namespace sim
}  // namespace sf
