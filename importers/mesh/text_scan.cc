#include "importers/mesh/text_scan.h"

#include <cstdlib>

#include "core/error.h"

namespace vdtm::mesh_detail {

std::string ReadAll(std::istream& in) {
  std::string data;
  std::streambuf* buffer = in.rdbuf();
  if (buffer == nullptr) return data;
  const std::streampos start = buffer->pubseekoff(0, std::ios::cur, std::ios::in);
  const std::streampos end = buffer->pubseekoff(0, std::ios::end, std::ios::in);
  if (start != std::streampos(-1) && end != std::streampos(-1) && end >= start) {
    buffer->pubseekpos(start, std::ios::in);
    data.resize(static_cast<size_t>(end - start));
    data.resize(static_cast<size_t>(buffer->sgetn(data.data(), static_cast<std::streamsize>(data.size()))));
  }
  // Whatever the length did not cover, or all of it for streams that cannot seek.
  char chunk[1 << 16];
  for (std::streamsize n; (n = buffer->sgetn(chunk, sizeof chunk)) > 0;) data.append(chunk, n);
  return data;
}

void ThrowAtLine(const std::string& name, int64_t line, const std::string& message) {
  throw InputError(InputLocation{name, line, -1}, message);
}

bool ParseDouble(std::string_view token, double* value) {
  if (token.size() > 1 && token[0] == '+' && token[1] != '-') token.remove_prefix(1);
  const char* end = token.data() + token.size();
  const auto [ptr, ec] = std::from_chars(token.data(), end, *value);
  if (ptr != end) return false;
  if (ec == std::errc::result_out_of_range) {
    // from_chars leaves the value unset on overflow and underflow; strtod gives ±inf or the
    // nearest denormal (or zero), which is what the readers report or keep.
    *value = std::strtod(std::string(token).c_str(), nullptr);
    return true;
  }
  return ec == std::errc();
}

}  // namespace vdtm::mesh_detail
