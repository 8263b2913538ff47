// libpng encoding/decoding to and from memory; see png.h.
#include "slowfeat/host/png.h"

#include <png.h>

#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "slowfeat/host/files.h"

namespace sf {
namespace host {
namespace {

// libpng reports errors by longjmp (C code: C++ exceptions must not unwind through it).
// The handler keeps the message; the caller turns it into an exception after the jump.
struct ErrorSlot {
  char message[256];
};
void on_error(png_structp png, png_const_charp message) {
  auto* slot = static_cast<ErrorSlot*>(png_get_error_ptr(png));
  std::snprintf(slot->message, sizeof(slot->message), "%s", message);
  png_longjmp(png, 1);
}
void on_warning(png_structp, png_const_charp) {}

void append(png_structp png, png_bytep data, png_size_t n) {
  auto* out = static_cast<std::vector<uint8_t>*>(png_get_io_ptr(png));
  out->insert(out->end(), data, data + n);
}
void no_flush(png_structp) {}

struct Reader {
  const std::vector<uint8_t>* bytes;
  size_t offset;
};
void consume(png_structp png, png_bytep data, png_size_t n) {
  auto* r = static_cast<Reader*>(png_get_io_ptr(png));
  if (r->offset + n > r->bytes->size()) png_error(png, "file ends early");
  std::memcpy(data, r->bytes->data() + r->offset, n);
  r->offset += n;
}

}  // namespace

void write_png_rgb(const std::string& path, const uint8_t* pixels, int width, int height) {
  if (width <= 0 || height <= 0) throw std::runtime_error(path + ": empty image");
  ErrorSlot error{};
  std::vector<uint8_t> encoded;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &error, on_error, on_warning);
  if (png == nullptr) throw std::runtime_error(path + ": png_create_write_struct failed");
  png_infop info = png_create_info_struct(png);
  if (info == nullptr || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw std::runtime_error(path + ": PNG encoding failed: " + error.message);
  }
  png_set_write_fn(png, &encoded, append, no_flush);
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 8,
               PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = 0; y < height; ++y) {
    png_write_row(png, pixels + static_cast<size_t>(y) * static_cast<size_t>(width) * 3);
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  write_file_atomic(path, encoded.data(), encoded.size());
}

RgbImage read_png_rgb(const std::string& path) {
  const std::vector<uint8_t> bytes = read_file(path);
  if (bytes.size() < 8 || png_sig_cmp(bytes.data(), 0, 8) != 0) {
    throw std::runtime_error(path + ": not a PNG file");
  }
  ErrorSlot error{};
  RgbImage image;
  Reader reader{&bytes, 0};
  volatile bool bad_format = false;  // volatile: read after a possible longjmp
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &error, on_error, on_warning);
  if (png == nullptr) throw std::runtime_error(path + ": png_create_read_struct failed");
  png_infop info = png_create_info_struct(png);
  if (info == nullptr || setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    throw std::runtime_error(path + ": PNG decoding failed: " + error.message);
  }
  png_set_read_fn(png, &reader, consume);
  png_read_info(png, info);
  const int depth = png_get_bit_depth(png, info);
  const int type = png_get_color_type(png, info);
  if (depth != 8 || (type != PNG_COLOR_TYPE_RGB && type != PNG_COLOR_TYPE_RGB_ALPHA)) {
    bad_format = true;
  } else {
    if (type == PNG_COLOR_TYPE_RGB_ALPHA) png_set_strip_alpha(png);
    png_read_update_info(png, info);
    image.width = static_cast<int>(png_get_image_width(png, info));
    image.height = static_cast<int>(png_get_image_height(png, info));
    image.pixels.resize(static_cast<size_t>(image.width) * static_cast<size_t>(image.height) * 3);
    for (int y = 0; y < image.height; ++y) {
      png_read_row(png, image.pixels.data() + static_cast<size_t>(y) * static_cast<size_t>(image.width) * 3,
                   nullptr);
    }
  }
  png_destroy_read_struct(&png, &info, nullptr);
  if (bad_format) throw std::runtime_error(path + ": expected an 8-bit RGB or RGBA PNG");
  return image;
}

RgbImage upscale(const uint8_t* pixels, int width, int height, int factor) {
  RgbImage out;
  out.width = width * factor;
  out.height = height * factor;
  out.pixels.resize(static_cast<size_t>(out.width) * out.height * 3);
  for (int y = 0; y < out.height; ++y) {
    for (int x = 0; x < out.width; ++x) {
      const uint8_t* s = pixels + (static_cast<size_t>(y / factor) * width + x / factor) * 3;
      uint8_t* d = out.pixels.data() + (static_cast<size_t>(y) * out.width + x) * 3;
      d[0] = s[0];
      d[1] = s[1];
      d[2] = s[2];
    }
  }
  return out;
}

}  // namespace host
}  // namespace sf
