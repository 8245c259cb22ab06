// Every floating-point flag of every subcommand refuses NaN and infinities: CLI11's Range
// compares with < and >, which NaN passes ("--scale nan" rendered a 1x1 image).
#include <cmath>
#include <cstdlib>
#include <string>

#include "cli/commands.h"

namespace vdtm::cli {
namespace {

void RejectIn(CLI::App& app, const CLI::Validator& finite) {
  for (CLI::Option* option : app.get_options()) {
    if (option->get_type_name().rfind("FLOAT", 0) == 0) option->check(finite);
  }
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) RejectIn(*sub, finite);
}

}  // namespace

void RejectNonFiniteNumbers(CLI::App& app) {
  const CLI::Validator finite(
      [](std::string& input) -> std::string {
        char* end = nullptr;
        const double value = std::strtod(input.c_str(), &end);
        if (end != input.c_str() && !std::isfinite(value)) {
          return "expected a finite number, got '" + input + "'";
        }
        return "";
      },
      "");
  RejectIn(app, finite);
}

}  // namespace vdtm::cli
