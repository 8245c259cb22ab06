// One function per subcommand; each adds its CLI11 sub-app to `app` and returns a callable that
// runs it. main() is the only place exceptions become exit codes.
#pragma once

#include <functional>

#include <CLI/CLI.hpp>

namespace vdtm::cli {

using Runner = std::function<int()>;

// Each registers `app.add_subcommand(...)` and sets *runner to run it when it was chosen.
void RegisterInfo(CLI::App& app, Runner* runner);
void RegisterSynth(CLI::App& app, Runner* runner);
void RegisterRender(CLI::App& app, Runner* runner);
void RegisterProxy(CLI::App& app, Runner* runner);
void RegisterFlyaround(CLI::App& app, Runner* runner);
void RegisterRefine(CLI::App& app, Runner* runner);
void RegisterEval(CLI::App& app, Runner* runner);
void RegisterBench(CLI::App& app, Runner* runner);

}  // namespace vdtm::cli
