// GIF89a encoder: global palette, one image per frame, variable-width LZW; see gif.h.
#include "slowfeat/host/gif.h"

#include <algorithm>
#include <stdexcept>

#include "slowfeat/host/files.h"

namespace sf {
namespace host {
namespace {

constexpr int kCubeLevels = 6;
constexpr int kCubeSize = kCubeLevels * kCubeLevels * kCubeLevels;  // 216
constexpr size_t kMaxExact = 256 - kCubeSize;

void put16(std::vector<uint8_t>* out, int v) {
  out->push_back(static_cast<uint8_t>(v & 0xff));
  out->push_back(static_cast<uint8_t>((v >> 8) & 0xff));
}

int cube_level(uint8_t v) { return (v * (kCubeLevels - 1) + 127) / 255; }

// LZW with 8-bit roots (minimum code size 8), codes up to 12 bits, LSB-first packing.
class LzwWriter {
 public:
  explicit LzwWriter(std::vector<uint8_t>* out) : out_(out), dict_(4096 * 256, -1) {}

  void encode(const std::vector<uint8_t>& indices) {
    bytes_.clear();
    acc_ = 0;
    nbits_ = 0;
    reset();
    emit(kClear);
    int prefix = indices[0];
    for (size_t i = 1; i < indices.size(); ++i) {
      const int k = indices[i];
      const size_t key = static_cast<size_t>(prefix) * 256 + static_cast<size_t>(k);
      if (dict_[key] >= 0) {
        prefix = dict_[key];
        continue;
      }
      emit(prefix);
      if (next_ < 4096) {
        dict_[key] = static_cast<int16_t>(next_++);
        // The decoder widens its codes one entry later than it adds them.
        if (next_ > (1 << bits_) && bits_ < 12) ++bits_;
      } else {
        emit(kClear);
        reset();
      }
      prefix = k;
    }
    emit(prefix);
    emit(kEnd);
    if (nbits_ > 0) bytes_.push_back(static_cast<uint8_t>(acc_ & 0xff));
    // Sub-blocks of at most 255 bytes, then the block terminator.
    for (size_t i = 0; i < bytes_.size(); i += 255) {
      const size_t n = std::min<size_t>(255, bytes_.size() - i);
      out_->push_back(static_cast<uint8_t>(n));
      out_->insert(out_->end(), bytes_.begin() + static_cast<std::ptrdiff_t>(i),
                   bytes_.begin() + static_cast<std::ptrdiff_t>(i + n));
    }
    out_->push_back(0);
  }

 private:
  static constexpr int kClear = 256;
  static constexpr int kEnd = 257;

  void reset() {
    std::fill(dict_.begin(), dict_.end(), static_cast<int16_t>(-1));
    next_ = 258;
    bits_ = 9;
  }
  void emit(int code) {
    acc_ |= static_cast<uint32_t>(code) << nbits_;
    nbits_ += bits_;
    while (nbits_ >= 8) {
      bytes_.push_back(static_cast<uint8_t>(acc_ & 0xff));
      acc_ >>= 8;
      nbits_ -= 8;
    }
  }

  std::vector<uint8_t>* out_;
  std::vector<int16_t> dict_;
  std::vector<uint8_t> bytes_;
  uint32_t acc_ = 0;
  int nbits_ = 0;
  int next_ = 258;
  int bits_ = 9;
};

}  // namespace

void write_gif_rgb(const std::string& path, const std::vector<const uint8_t*>& frames, int width,
                   int height, int delay_centiseconds,
                   const std::vector<std::array<uint8_t, 3>>& exact) {
  if (frames.empty() || width <= 0 || height <= 0 || width > 65535 || height > 65535) {
    throw std::runtime_error(path + ": no frames or a bad GIF size");
  }
  if (exact.size() > kMaxExact) throw std::runtime_error(path + ": too many exact GIF colours");
  std::vector<uint8_t> out = {'G', 'I', 'F', '8', '9', 'a'};
  put16(&out, width);
  put16(&out, height);
  out.push_back(0xF7);  // global colour table of 256 entries, 8-bit colour resolution
  out.push_back(0);     // background colour index
  out.push_back(0);     // pixel aspect ratio: unspecified
  // Palette: the cube first (indices 0..215), then the exact colours, padded to 256.
  for (int r = 0; r < kCubeLevels; ++r) {
    for (int g = 0; g < kCubeLevels; ++g) {
      for (int b = 0; b < kCubeLevels; ++b) {
        for (int v : {r, g, b}) out.push_back(static_cast<uint8_t>(v * 255 / (kCubeLevels - 1)));
      }
    }
  }
  for (size_t i = 0; i < kMaxExact; ++i) {
    for (int c = 0; c < 3; ++c) out.push_back(i < exact.size() ? exact[i][static_cast<size_t>(c)] : 0);
  }
  // NETSCAPE2.0 application extension: loop forever.
  const uint8_t loop[] = {0x21, 0xFF, 0x0B, 'N', 'E', 'T', 'S', 'C', 'A', 'P', 'E', '2', '.', '0',
                          0x03, 0x01, 0x00, 0x00, 0x00};
  out.insert(out.end(), loop, loop + sizeof(loop));
  const size_t n = static_cast<size_t>(width) * static_cast<size_t>(height);
  std::vector<uint8_t> indices(n);
  LzwWriter lzw(&out);
  for (const uint8_t* frame : frames) {
    for (size_t i = 0; i < n; ++i) {
      const uint8_t* p = frame + 3 * i;
      int index = -1;
      for (size_t e = 0; e < exact.size() && index < 0; ++e) {
        if (p[0] == exact[e][0] && p[1] == exact[e][1] && p[2] == exact[e][2]) {
          index = kCubeSize + static_cast<int>(e);
        }
      }
      if (index < 0) index = (cube_level(p[0]) * kCubeLevels + cube_level(p[1])) * kCubeLevels + cube_level(p[2]);
      indices[i] = static_cast<uint8_t>(index);
    }
    // Graphic control extension: delay, no transparency, keep the frame (disposal 1).
    const uint8_t gce[] = {0x21, 0xF9, 0x04, 0x04, 0, 0, 0x00, 0x00};
    out.insert(out.end(), gce, gce + sizeof(gce));
    out[out.size() - 4] = static_cast<uint8_t>(delay_centiseconds & 0xff);
    out[out.size() - 3] = static_cast<uint8_t>((delay_centiseconds >> 8) & 0xff);
    out.push_back(0x2C);  // image descriptor
    put16(&out, 0);
    put16(&out, 0);
    put16(&out, width);
    put16(&out, height);
    out.push_back(0);  // no local colour table, not interlaced
    out.push_back(8);  // LZW minimum code size
    lzw.encode(indices);
  }
  out.push_back(0x3B);  // trailer
  write_file_atomic(path, out.data(), out.size());
}

}  // namespace host
}  // namespace sf
