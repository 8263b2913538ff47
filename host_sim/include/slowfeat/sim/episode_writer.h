// Episode strips: an episode's frames tiled into one PNG (row-major, `columns` per row,
// each frame enlarged `scale` times, 2-pixel dark separators) so a person can look at what
// the agent saw. Frames are collected in memory and written atomically at the end.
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

}  // namespace sim
}  // namespace sf
