// Animated GIF (GIF89a, looping) for people to watch episodes. GIF has at most 256 colours:
// the palette holds the caller's `exact` colours (drawn without error, e.g. a scene's
// palette) followed by a 6x6x6 colour cube for everything else (anti-aliased edges, random
// colours), so the animation is a faithful but quantised view. Atomic write; errors are
// std::runtime_error naming the path.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace sf {
namespace host {

// frames: each width * height * 3 bytes (RGB, HWC). delay in 1/100 s per frame.
// At most 40 exact colours.
void write_gif_rgb(const std::string& path, const std::vector<const uint8_t*>& frames, int width,
                   int height, int delay_centiseconds,
                   const std::vector<std::array<uint8_t, 3>>& exact);

}  // namespace host
}  // namespace sf
