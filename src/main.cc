// vdtm: view-dependent texture mapping from photographs and a COLMAP reconstruction.
#include <csignal>
#include <cstdio>
#include <exception>

#include <CLI/CLI.hpp>

#include "cli/commands.h"
#include "core/allocator.h"
#include "core/error.h"

int main(int argc, char** argv) {
  vdtm::UseHugePagesForLargeBuffers(argv);
  vdtm::KeepFreedMemoryForReuse();
  // A file size limit (ulimit -f) then fails the write with EFBIG, which is reported with the
  // file's name and cleans up its temporary, instead of killing vdtm mid-write.
  std::signal(SIGXFSZ, SIG_IGN);
  CLI::App app{"vdtm: novel views and fly-arounds from photographs by view-dependent texture mapping"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "vdtm 0.1.0");

  vdtm::cli::Runner runner;
  vdtm::cli::RegisterInfo(app, &runner);
  vdtm::cli::RegisterSynth(app, &runner);
  vdtm::cli::RegisterRender(app, &runner);
  vdtm::cli::RegisterProxy(app, &runner);
  vdtm::cli::RegisterFlyaround(app, &runner);
  vdtm::cli::RegisterRefine(app, &runner);
  vdtm::cli::RegisterRelief(app, &runner);
  vdtm::cli::RegisterEval(app, &runner);
  vdtm::cli::RegisterBench(app, &runner);
  vdtm::cli::RegisterPrepare(app, &runner);
  vdtm::cli::RegisterExportWeb(app, &runner);
  vdtm::cli::RejectNonFiniteNumbers(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    return runner ? runner() : 2;
  } catch (const vdtm::InputError& e) {
    std::fprintf(stderr, "vdtm: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vdtm: error: %s\n", e.what());
    return 1;
  }
}
