// Errors in four tiers (see STYLE.md):
//   1. bad user input (files, flags, paths): InputError, naming path:line (or byte offset) and
//      what was expected;
//   2. options: a Validate(std::string* why) method on each options struct;
//   3. normal geometric outcomes (behind the camera, outside the image): std::optional / bool;
//   4. broken invariants: VDTM_CHECK, always on, aborts with a message.
// Exceptions become exit codes in main() alone.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace vdtm {

// Where in a user file something went wrong. Exactly one of line / byte_offset is meaningful,
// or neither for whole-file problems (missing, unreadable).
struct InputLocation {
  std::string path;
  int64_t line = -1;         // 1-based line of a text file, or -1
  int64_t byte_offset = -1;  // 0-based byte offset into a binary file, or -1

  std::string ToString() const;
};

// Bad user input. what() reads "path:line: message", "path: byte N: message" or "path: message".
class InputError : public std::runtime_error {
 public:
  InputError(InputLocation location, const std::string& message);
  InputError(const std::string& path, const std::string& message);

  const InputLocation& location() const { return location_; }
  const std::string& message() const { return message_; }

 private:
  InputLocation location_;
  std::string message_;
};

[[noreturn]] void CheckFailed(const char* file, int line, const char* condition,
                              const std::string& message);

}  // namespace vdtm

// Always-on invariant check: a failure is a bug in vdtm, never a user error.
#define VDTM_CHECK(condition)                                         \
  do {                                                                \
    if (!(condition)) ::vdtm::CheckFailed(__FILE__, __LINE__, #condition, ""); \
  } while (false)

#define VDTM_CHECK_MSG(condition, message)                                  \
  do {                                                                      \
    if (!(condition)) ::vdtm::CheckFailed(__FILE__, __LINE__, #condition, (message)); \
  } while (false)
