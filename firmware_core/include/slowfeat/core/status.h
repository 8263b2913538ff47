// Status: the error type of firmware_core. No exceptions on the controller, so every
// fallible call returns a Status (or a Result<T>) and callers check it. Messages are static
// strings: nothing allocates to report an error.
#pragma once

#include <cstdint>

namespace sf {

enum class StatusCode : uint8_t {
  kOk = 0,
  kInvalidArgument,  // a caller passed a value outside the documented domain
  kOutOfMemory,      // the arena or a caller buffer is too small
  kBadMagic,         // a blob does not start with the expected magic number
  kBadVersion,       // a blob has a format version this build cannot read
  kWrongKind,        // a valid blob of another kind (a projection where a model was expected)
  kTruncated,        // data ends before the structure it announces
  kCorrupt,          // checksum mismatch or an inconsistent field
  kNotFound,         // a named entry is absent
  kShapeMismatch,    // tensor shapes or dtypes disagree with what was expected
  kNumerical,        // NaN/Inf input, a singular matrix, a solver that did not converge
  kIoError,          // host only: a file could not be read or written
  kUnreachable,      // a geometric target outside the reachable set (e.g. inverse kinematics)
};

// Human-readable name of a code, e.g. "corrupt". Never null.
const char* status_code_name(StatusCode code);

class [[nodiscard]] Status {
 public:
  constexpr Status() = default;
  constexpr Status(StatusCode code, const char* message) : code_(code), message_(message) {}

  static constexpr Status ok() { return Status(); }

  constexpr bool is_ok() const { return code_ == StatusCode::kOk; }
  constexpr StatusCode code() const { return code_; }
  // Static text describing what went wrong; "" for ok.
  constexpr const char* message() const { return message_; }

 private:
  StatusCode code_ = StatusCode::kOk;
  const char* message_ = "";
};

// A value or the Status explaining why there is none. T must be default-constructible
// (firmware types are plain structs and views, so this costs nothing and needs no union).
template <typename T>
class [[nodiscard]] Result {
 public:
  constexpr Result(T value) : value_(value) {}  // NOLINT: implicit by design
  constexpr Result(Status status) : status_(status) {}  // NOLINT: implicit by design

  constexpr bool is_ok() const { return status_.is_ok(); }
  constexpr const Status& status() const { return status_; }
  constexpr const T& value() const { return value_; }
  constexpr T& value() { return value_; }

 private:
  T value_{};
  Status status_{};
};

}  // namespace sf

// Propagates a non-ok Status to the caller.
#define SF_RETURN_IF_ERROR(expr)            \
  do {                                      \
    ::sf::Status sf_status_ = (expr);       \
    if (!sf_status_.is_ok()) return sf_status_; \
  } while (0)
