// One function per subcommand; each adds its CLI11 sub-app to `app` and returns a callable that
// runs it. main() is the only place exceptions become exit codes.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>

#include <CLI/CLI.hpp>

namespace vdtm {
struct EvalViewSet;
class OutputPolicy;
struct Project;
struct ProjectOptions;
}  // namespace vdtm

namespace vdtm::cli {

using Runner = std::function<int()>;

// Each registers `app.add_subcommand(...)` and sets *runner to run it when it was chosen.
void RegisterInfo(CLI::App& app, Runner* runner);
void RegisterSynth(CLI::App& app, Runner* runner);
void RegisterRender(CLI::App& app, Runner* runner);
void RegisterProxy(CLI::App& app, Runner* runner);
void RegisterFlyaround(CLI::App& app, Runner* runner);
void RegisterRefine(CLI::App& app, Runner* runner);
void RegisterRelief(CLI::App& app, Runner* runner);
void RegisterEval(CLI::App& app, Runner* runner);
void RegisterBench(CLI::App& app, Runner* runner);
void RegisterPrepare(CLI::App& app, Runner* runner);
void RegisterExportWeb(CLI::App& app, Runner* runner);

// Refuses (InputError naming `flag`) a width x height frame, supersampled, that cannot fit in
// this machine's memory (core/memory_budget.h), before any work.
void CheckFrameFitsInMemory(int width, int height, int supersample, const std::string& flag);

// Adds to every floating-point option of `app` and its subcommands a check that refuses NaN
// and infinities (call after registering the subcommands).
void RejectNonFiniteNumbers(CLI::App& app);

// The views `eval` and `bench` score and the size they are scored at (defined in eval.cc).
struct ViewFlags {
  std::filesystem::path views_dir;     // --views: a COLMAP model (or its workspace)
  std::filesystem::path views_images;  // --views-images
  std::string size;                    // --size WxH
  double scale = 1.0;                  // --scale
};
// Adds --views (described by `views_help`), --views-images, --size and --scale; returns --views.
CLI::Option* AddViewFlags(CLI::App* command, ViewFlags* flags, const std::string& views_help);
// The held-out views of --views or, without it, leave-one-out over `sample` photos (0 = all).
// Throws InputError for a malformed --size or a missing view.
EvalViewSet LoadScoredViews(const ViewFlags& flags, const Project& project, size_t sample);
// The inputs of a scoring command (the project's parts, --views, --views-images), to check its
// output folder against.
OutputPolicy ScoringInputs(const ProjectOptions& project, const ViewFlags& flags);
// LoadProject, and an InputError when the project has no proxy mesh (rendering needs one): the
// message lists the files looked for, then `remedy`. The one check of every rendering command.
Project LoadProjectWithMesh(const ProjectOptions& options,
                            const std::string& remedy = ": rendering needs one");

}  // namespace vdtm::cli
