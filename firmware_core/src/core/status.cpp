#include "slowfeat/core/status.h"

namespace sf {

const char* status_code_name(StatusCode code) {
  switch (code) {
    case StatusCode::kOk: return "ok";
    case StatusCode::kInvalidArgument: return "invalid argument";
    case StatusCode::kOutOfMemory: return "out of memory";
    case StatusCode::kBadMagic: return "bad magic";
    case StatusCode::kBadVersion: return "unsupported version";
    case StatusCode::kWrongKind: return "wrong kind";
    case StatusCode::kTruncated: return "truncated";
    case StatusCode::kCorrupt: return "corrupt";
    case StatusCode::kNotFound: return "not found";
    case StatusCode::kShapeMismatch: return "shape mismatch";
    case StatusCode::kNumerical: return "numerical error";
    case StatusCode::kIoError: return "i/o error";
    case StatusCode::kUnreachable: return "unreachable";
  }
  return "unknown";
}

}  // namespace sf
