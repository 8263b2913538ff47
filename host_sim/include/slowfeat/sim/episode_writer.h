// Episode pictures so a person can look at what the agent saw: a strip (the frames tiled
// into one PNG, row-major, `columns` per row, each enlarged `scale` times, 2-pixel dark
// separators) or a looping animated GIF. Frames are collected in memory and written
// atomically at the end.
#pragma once

#include <string>
#include <vector>

#include "slowfeat/host/png.h"
#include "slowfeat/sim/rasterizer.h"

namespace sf {
namespace sim {

host::RgbImage tile_frames(const std::vector<Frame>& frames, int columns, int scale);
void write_episode_strip(const std::string& path, const std::vector<Frame>& frames, int columns,
                         int scale);
// The scene's palette colours are exact in the GIF; blended edges and distractor colours
// are quantised to a 6x6x6 cube. delay in 1/100 s per frame.
void write_episode_gif(const std::string& path, const std::vector<Frame>& frames, int scale,
                       int delay_centiseconds);

}  // namespace sim
}  // namespace sf
