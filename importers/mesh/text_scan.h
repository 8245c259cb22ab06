// Private to the mesh readers: scanning a text (or text-headed) file held in memory. Lines end at
// '\n'; a '\r' before it, like the other ASCII white space but '\n', is a blank that separates
// tokens. The scanners are inline because the ASCII body decoders call them once per value.
#pragma once

#include <charconv>
#include <cstddef>
#include <cstdint>
#include <istream>
#include <string>
#include <string_view>
#include <system_error>

namespace vdtm::mesh_detail {

// The rest of the stream, read in one pass (sized once when the stream can tell its length).
std::string ReadAll(std::istream& in);

// Throws InputError naming `name:line`.
[[noreturn]] void ThrowAtLine(const std::string& name, int64_t line, const std::string& message);

inline bool IsBlank(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}

// The next line of `data` from `pos` without its '\n' (a trailing '\r' stays: blanks are
// skipped by the tokeniser); false at the end of the data.
inline bool NextLine(std::string_view data, size_t& pos, std::string_view& line) {
  if (pos >= data.size()) return false;
  const size_t end = data.find('\n', pos);
  if (end == std::string_view::npos) {
    line = data.substr(pos);
    pos = data.size();
  } else {
    line = data.substr(pos, end - pos);
    pos = end + 1;
  }
  return true;
}

// The next blank-separated token of `rest` (empty at the end), removed from `rest` with the
// blanks before it.
inline std::string_view NextToken(std::string_view& rest) {
  size_t begin = 0;
  while (begin < rest.size() && IsBlank(rest[begin])) ++begin;
  size_t end = begin;
  while (end < rest.size() && !IsBlank(rest[end])) ++end;
  const std::string_view token = rest.substr(begin, end - begin);
  rest.remove_prefix(end);
  return token;
}

// The whole token as a number; a leading '+' is allowed. Overflow gives ±inf (for the caller to
// reject as non-finite), underflow a denormal or zero.
bool ParseDouble(std::string_view token, double* value);

// The whole token as an integer; a leading '+' is allowed.
inline bool ParseInt(std::string_view token, int64_t* value) {
  if (token.size() > 1 && token[0] == '+' && token[1] != '-') token.remove_prefix(1);
  const char* end = token.data() + token.size();
  const auto [ptr, ec] = std::from_chars(token.data(), end, *value);
  return ec == std::errc() && ptr == end;
}

}  // namespace vdtm::mesh_detail
