// Mathematical constants, one definition for the whole library (std::numbers' values).
#pragma once

#include <numbers>

namespace vdtm {

inline constexpr double kPi = std::numbers::pi;

}  // namespace vdtm
