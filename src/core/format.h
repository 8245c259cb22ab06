// printf-style formatting into a std::string: libfmt's sprintf, which checks the arguments'
// types (no buffer to size, no silent truncation) and formats as C's printf does.
#pragma once

#include <fmt/printf.h>

#include <string>

namespace vdtm {

template <typename... Args>
std::string Format(const char* format, const Args&... args) {
  return fmt::sprintf(format, args...);
}

}  // namespace vdtm
