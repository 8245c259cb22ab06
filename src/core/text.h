// Small text helpers for messages.
#pragma once

#include <string>

namespace vdtm {

// `text` (a library's or a program's complaint) as one line of a message: trailing line breaks
// dropped, inner ones joined with "; ".
std::string OneLine(std::string text);

}  // namespace vdtm
