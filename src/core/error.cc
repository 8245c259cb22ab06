#include "core/error.h"

#include <cstdio>
#include <cstdlib>

namespace vdtm {

std::string InputLocation::ToString() const {
  if (line >= 0) return path + ":" + std::to_string(line);
  if (byte_offset >= 0) return path + ": byte " + std::to_string(byte_offset);
  return path;
}

InputError::InputError(InputLocation location, const std::string& message)
    : std::runtime_error(location.ToString() + ": " + message),
      location_(std::move(location)),
      message_(message) {}

InputError::InputError(const std::string& path, const std::string& message)
    : InputError(InputLocation{path, -1, -1}, message) {}

void CheckFailed(const char* file, int line, const char* condition, const std::string& message) {
  std::fprintf(stderr, "vdtm: internal check failed at %s:%d: %s%s%s\n", file, line, condition,
               message.empty() ? "" : ": ", message.c_str());
  std::fflush(stderr);
  std::abort();
}

}  // namespace vdtm
