// Non-owning views: Span<T> (pointer + length, C++17 has no std::span) and TensorView<T>
// (a Span with a row-major shape of rank <= 4). Views never allocate and never own.
#pragma once

#include <cstddef>
#include <cstdint>

namespace sf {

template <typename T>
class Span {
 public:
  constexpr Span() = default;
  constexpr Span(T* data, size_t size) : data_(data), size_(size) {}
  template <size_t N>
  constexpr Span(T (&array)[N]) : data_(array), size_(N) {}  // NOLINT: implicit like std::span
  // Span<T> converts to Span<const T>.
  template <typename U>
  constexpr Span(const Span<U>& other) : data_(other.data()), size_(other.size()) {}  // NOLINT

  constexpr T* data() const { return data_; }
  constexpr size_t size() const { return size_; }
  constexpr size_t size_bytes() const { return size_ * sizeof(T); }
  constexpr bool empty() const { return size_ == 0; }
  constexpr T& operator[](size_t i) const { return data_[i]; }
  constexpr T* begin() const { return data_; }
  constexpr T* end() const { return data_ + size_; }
  // Elements [offset, offset + count); the caller guarantees the range is inside.
  constexpr Span subspan(size_t offset, size_t count) const { return Span(data_ + offset, count); }

 private:
  T* data_ = nullptr;
  size_t size_ = 0;
};

// Row-major shape of rank 0..4. Unused trailing dims are 1 so that size() is a plain product.
struct Shape {
  static constexpr int kMaxRank = 4;
  int rank = 0;
  uint32_t dims[kMaxRank] = {1, 1, 1, 1};

  constexpr Shape() = default;
  constexpr Shape(uint32_t d0) : rank(1), dims{d0, 1, 1, 1} {}  // NOLINT: implicit for brevity
  constexpr Shape(uint32_t d0, uint32_t d1) : rank(2), dims{d0, d1, 1, 1} {}
  constexpr Shape(uint32_t d0, uint32_t d1, uint32_t d2) : rank(3), dims{d0, d1, d2, 1} {}
  constexpr Shape(uint32_t d0, uint32_t d1, uint32_t d2, uint32_t d3)
      : rank(4), dims{d0, d1, d2, d3} {}

  constexpr size_t size() const {
    return static_cast<size_t>(dims[0]) * dims[1] * dims[2] * dims[3];
  }
  constexpr bool operator==(const Shape& o) const {
    if (rank != o.rank) return false;
    for (int i = 0; i < kMaxRank; ++i)
      if (dims[i] != o.dims[i]) return false;
    return true;
  }
  constexpr bool operator!=(const Shape& o) const { return !(*this == o); }
};

template <typename T>
class TensorView {
 public:
  constexpr TensorView() = default;
  constexpr TensorView(T* data, Shape shape) : data_(data), shape_(shape) {}
  template <typename U>
  constexpr TensorView(const TensorView<U>& o) : data_(o.data()), shape_(o.shape()) {}  // NOLINT

  constexpr T* data() const { return data_; }
  constexpr const Shape& shape() const { return shape_; }
  constexpr size_t size() const { return shape_.size(); }
  constexpr uint32_t dim(int i) const { return shape_.dims[i]; }
  constexpr Span<T> flat() const { return Span<T>(data_, size()); }
  constexpr T& operator[](size_t i) const { return data_[i]; }
  constexpr T& at(uint32_t i0, uint32_t i1) const { return data_[i0 * shape_.dims[1] + i1]; }
  constexpr T& at(uint32_t i0, uint32_t i1, uint32_t i2) const {
    return data_[(i0 * shape_.dims[1] + i1) * shape_.dims[2] + i2];
  }
  constexpr T& at(uint32_t i0, uint32_t i1, uint32_t i2, uint32_t i3) const {
    return data_[((i0 * shape_.dims[1] + i1) * shape_.dims[2] + i2) * shape_.dims[3] + i3];
  }

 private:
  T* data_ = nullptr;
  Shape shape_{};
};

}  // namespace sf
