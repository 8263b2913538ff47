// The GIF encoder, checked by decoding its output with an independent minimal GIF decoder.
#include "slowfeat/host/gif.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <string>
#include <vector>

#include "slowfeat/core/rng.h"
#include "slowfeat/host/files.h"
#include "slowfeat/sim/episode_writer.h"

namespace {

struct Decoded {
  int width = 0, height = 0, loops = -1;
  std::vector<uint8_t> palette;              // 256 * 3
  std::vector<std::vector<uint8_t>> frames;  // RGB
  std::vector<int> delays;
};

// LZW decoding as in the GIF89a specification (appendix F).
std::vector<uint8_t> lzw_decode(const std::vector<uint8_t>& data, int min_size, size_t n) {
  const int clear = 1 << min_size, end = clear + 1;
  std::vector<std::vector<uint8_t>> table;
  auto reset = [&] {
    table.assign(static_cast<size_t>(end + 1), {});
    for (int i = 0; i < clear; ++i) table[static_cast<size_t>(i)] = {static_cast<uint8_t>(i)};
  };
  reset();
  int bits = min_size + 1, prev = -1;
  size_t pos = 0;
  std::vector<uint8_t> out;
  for (;;) {
    int code = 0;
    for (int b = 0; b < bits; ++b, ++pos) {
      if (pos / 8 >= data.size()) return out;
      code |= ((data[pos / 8] >> (pos % 8)) & 1) << b;
    }
    if (code == clear) {
      reset();
      bits = min_size + 1;
      prev = -1;
      continue;
    }
    if (code == end) break;
    std::vector<uint8_t> entry;
    if (code < static_cast<int>(table.size())) {
      entry = table[static_cast<size_t>(code)];
      if (prev >= 0 && table.size() < 4096) {
        std::vector<uint8_t> add = table[static_cast<size_t>(prev)];
        add.push_back(entry[0]);
        table.push_back(add);
      }
    } else {
      EXPECT_EQ(code, static_cast<int>(table.size())) << "code beyond the table";
      entry = table[static_cast<size_t>(prev)];
      entry.push_back(entry[0]);
      table.push_back(entry);
    }
    out.insert(out.end(), entry.begin(), entry.end());
    if (static_cast<int>(table.size()) == (1 << bits) && bits < 12) ++bits;
    prev = code;
  }
  EXPECT_EQ(out.size(), n);
  return out;
}

Decoded decode(const std::vector<uint8_t>& f) {
  Decoded d;
  EXPECT_EQ(std::string(f.begin(), f.begin() + 6), "GIF89a");
  d.width = f[6] | f[7] << 8;
  d.height = f[8] | f[9] << 8;
  EXPECT_EQ(f[10], 0xF7);
  d.palette.assign(f.begin() + 13, f.begin() + 13 + 768);
  size_t p = 13 + 768;
  int delay = 0;
  while (p < f.size()) {
    if (f[p] == 0x3B) break;
    if (f[p] == 0x21) {
      const uint8_t label = f[p + 1];
      if (label == 0xF9) delay = f[p + 4] | f[p + 5] << 8;
      if (label == 0xFF && f[p + 14] == 3) d.loops = f[p + 16] | f[p + 17] << 8;
      p += 2;
      while (f[p] != 0) p += f[p] + 1u;
      ++p;
      continue;
    }
    EXPECT_EQ(f[p], 0x2C);
    const int min_size = f[p + 10];
    p += 11;
    std::vector<uint8_t> data;
    while (f[p] != 0) {
      data.insert(data.end(), f.begin() + static_cast<std::ptrdiff_t>(p + 1),
                  f.begin() + static_cast<std::ptrdiff_t>(p + 1 + f[p]));
      p += f[p] + 1u;
    }
    ++p;
    const size_t n = static_cast<size_t>(d.width) * static_cast<size_t>(d.height);
    const std::vector<uint8_t> idx = lzw_decode(data, min_size, n);
    std::vector<uint8_t> rgb(3 * n);
    for (size_t i = 0; i < n && i < idx.size(); ++i) {
      for (size_t c = 0; c < 3; ++c) rgb[3 * i + c] = d.palette[3 * idx[i] + c];
    }
    d.frames.push_back(rgb);
    d.delays.push_back(delay);
  }
  return d;
}

TEST(Gif, DecodesBackToExactAndQuantisedColours) {
  // Random noise fills the LZW dictionary many times over (clear codes); one exact colour.
  const int w = 200, h = 150;
  sf::Pcg32 rng(4);
  std::vector<uint8_t> a(3 * w * h), b(3 * w * h);
  for (uint8_t& v : a) v = static_cast<uint8_t>(rng.below(256));
  for (size_t i = 0; i < b.size(); i += 3) {
    const bool exact = (i / 3) % 7 < 3;
    b[i] = exact ? 200 : static_cast<uint8_t>(i % 256);
    b[i + 1] = exact ? 180 : 17;
    b[i + 2] = exact ? 140 : 250;
  }
  const std::string path = ::testing::TempDir() + "slowfeat_gif_test.gif";
  sf::host::write_gif_rgb(path, {a.data(), b.data()}, w, h, 12, {{200, 180, 140}});
  const Decoded d = decode(sf::host::read_file(path));
  ASSERT_EQ(d.width, w);
  ASSERT_EQ(d.height, h);
  EXPECT_EQ(d.loops, 0);
  ASSERT_EQ(d.frames.size(), 2u);
  EXPECT_EQ(d.delays[1], 12);
  int worst = 0;
  for (size_t i = 0; i < a.size(); ++i) worst = std::max(worst, std::abs(d.frames[0][i] - a[i]));
  EXPECT_LE(worst, 26);  // half a cube step (255 / 5 / 2)
  for (size_t i = 0; i < b.size(); i += 3) {
    if ((i / 3) % 7 < 3) {
      ASSERT_EQ(d.frames[1][i], 200);
      ASSERT_EQ(d.frames[1][i + 1], 180);
      ASSERT_EQ(d.frames[1][i + 2], 140);
    }
  }
}

TEST(Gif, EpisodeGifHasOneImagePerFrame) {
  std::vector<sf::sim::Frame> frames(3);
  for (size_t k = 0; k < frames.size(); ++k) frames[k].fill(static_cast<uint8_t>(60 * k));
  const std::string path = ::testing::TempDir() + "slowfeat_episode.gif";
  sf::sim::write_episode_gif(path, frames, 2, 10);
  const Decoded d = decode(sf::host::read_file(path));
  EXPECT_EQ(d.width, 128);
  ASSERT_EQ(d.frames.size(), 3u);
  EXPECT_EQ(d.frames[1][0], 60);   // (60, 60, 60) is the floor colour: exact
  EXPECT_EQ(d.frames[2][0], 102);  // 120 is quantised to the nearest cube level
}

}  // namespace
