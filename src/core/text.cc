#include "core/text.h"

namespace vdtm {

std::string OneLine(std::string text) {
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
  for (size_t at = text.find('\n'); at != std::string::npos; at = text.find('\n', at)) {
    const size_t from = at > 0 && text[at - 1] == '\r' ? at - 1 : at;
    text.replace(from, at + 1 - from, "; ");
  }
  return text;
}

}  // namespace vdtm
