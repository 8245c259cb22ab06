// `vdtm bench PROJECT [--views DIR] [-o DIR] [--modes A,B] [--repeats N] [--scaling]`: the
// speed/accuracy trade of the render modes (eval/bench.h) on the same views, and with
// --scaling how frame time grows with output pixels and with the number of photos.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>
#include <thread>

#include <tbb/task_arena.h>

#include "cli/commands.h"
#include "cli/mesh_flags.h"
#include "cli/project_flags.h"
#include "cli/render_flags.h"
#include "cli/source_flags.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "eval/bench.h"
#include "eval/bench_run.h"
#include "eval/evaluation.h"

namespace vdtm::cli {
namespace {

namespace fs = std::filesystem;

struct BenchCommandOptions {
  ProjectOptions project;
  ViewFlags views;
  fs::path output = "bench";
  std::string modes;
  int repeats = 3;
  size_t sample = 8;
  bool scaling = false;
  bool list_modes = false;
  SourceFlags sources;
  MeshFlags mesh;
};

// A mode's flags parsed as `vdtm render` parses them; false with CLI11's or Validate's reason
// when this build does not know a flag or the values do not validate.
bool ParseModeFlags(const std::string& flags, RenderOptions* options, std::string* why) {
  CLI::App app{"mode"};
  RenderFlags parsed;
  AddRenderFlags(&app, &parsed);
  try {
    app.parse(flags, false);
    *options = parsed.Resolve();
  } catch (const CLI::ParseError& e) {
    *why = std::string("not a render flag of this build (") + e.what() + ")";
    return false;
  } catch (const InputError& e) {
    *why = e.what();
    return false;
  }
  return true;
}

using ResolvedMode = BenchRunMode;

// The modes named (all when empty), less those whose flags this build lacks: those are printed
// and noted in *skipped.
std::vector<ResolvedMode> ResolveModes(const std::string& names, std::vector<std::string>* skipped) {
  const std::vector<BenchMode>& known = DefaultBenchModes();
  std::vector<BenchMode> chosen;
  if (names.empty()) {
    chosen = known;
  } else {
    std::stringstream list(names);
    std::string name;
    while (std::getline(list, name, ',')) {
      const auto it = std::find_if(known.begin(), known.end(),
                                   [&](const BenchMode& m) { return m.name == name; });
      if (it == known.end()) {
        std::string all;
        for (const BenchMode& m : known) all += (all.empty() ? "" : ", ") + m.name;
        throw InputError("--modes", "unknown mode '" + name + "'; known: " + all);
      }
      chosen.push_back(*it);
    }
  }
  std::vector<ResolvedMode> modes;
  for (const BenchMode& mode : chosen) {
    ResolvedMode resolved{mode, {}};
    std::string why;
    if (!ParseModeFlags(mode.flags, &resolved.options, &why)) {
      std::printf("skipped   %-18s `%s`: %s\n", mode.name.c_str(), mode.flags.c_str(), why.c_str());
      skipped->push_back(mode.name + " (`" + mode.flags + "`): " + why);
      continue;
    }
    modes.push_back(std::move(resolved));
  }
  if (modes.empty()) throw InputError("--modes", "no mode left to run");
  return modes;
}

template <typename Rows, typename Writer>
void WriteTable(const fs::path& path, const Rows& rows, Writer write) {
  WriteFileAtomically(path, [&](std::ostream& out) { write(out, rows); });
}

std::vector<ScalingRow> Scaling(const Project& project, const ProjectSources& sources,
                                const EvalViewSet& views, const std::vector<ResolvedMode>& all,
                                const BenchCommandOptions& options) {
  std::vector<ResolvedMode> modes;
  for (const ResolvedMode& m : all) {
    if (m.mode.name == "exact" || m.mode.name == "preselect") modes.push_back(m);
  }
  if (modes.empty()) {
    for (const char* name : {"exact", "preselect"}) {
      const std::vector<BenchMode>& known = DefaultBenchModes();
      const auto it = std::find_if(known.begin(), known.end(),
                                   [&](const BenchMode& m) { return m.name == name; });
      ResolvedMode resolved{*it, {}};
      std::string why;
      if (ParseModeFlags(it->flags, &resolved.options, &why)) modes.push_back(resolved);
    }
  }
  return RunScalingExperiment(*project.mesh, sources, views, modes, options.repeats,
                              options.output / "scaling_captures", [](const ScalingRow& row) {
                                if (row.sweep == "pixels") {
                                  std::printf("scaling   %-12s %5.2f MP %4dx%-4d %9.1f ms\n", row.mode.c_str(),
                                              row.megapixels(), row.width, row.height, row.ms_per_frame);
                                } else {
                                  std::printf("scaling   %-12s %3d photos %9.1f ms\n", row.mode.c_str(),
                                              row.photos, row.ms_per_frame);
                                }
                                std::fflush(stdout);
                              });
}

int RunBench(BenchCommandOptions& options) {
  if (options.list_modes) {
    for (const BenchMode& m : DefaultBenchModes()) {
      std::printf("%-18s %-55s %s\n", m.name.c_str(), m.flags.empty() ? "(defaults)" : m.flags.c_str(),
                  m.what.c_str());
    }
    return 0;
  }
  ScoringInputs(options.project, options.views).CheckFolder(options.output, "-o");
  std::error_code error;
  fs::create_directories(options.output, error);
  if (error) throw InputError(options.output.string(), "cannot create: " + error.message());
  RequireGnuplot(options.output);
  std::printf("cores     %u (std::thread::hardware_concurrency), TBB uses %d\n",
              std::thread::hardware_concurrency(), tbb::this_task_arena::max_concurrency());
  std::vector<std::string> skipped;
  const std::vector<ResolvedMode> modes = ResolveModes(options.modes, &skipped);

  Project project = LoadProjectWithMesh(options.project);
  const ProxyDetailReport detail = ReduceProjectMesh(&project, options.mesh, &options.sources);
  PrintProxyDetail(project, detail);
  const EvalViewSet views = LoadScoredViews(options.views, project, options.sample);
  const std::unique_ptr<ProjectSources> sources = LoadProjectSources(project);
  std::printf("views     %zu %s views at %dx%d from %zu photos; 1 warm-up, median of %d\n",
              views.views.size(), views.kind.c_str(), views.views[0].width,
              views.views[0].height, sources->names.size(), options.repeats);
  std::fflush(stdout);

  std::vector<BenchRow> rows = RunBenchModes(
      *project.mesh, *sources, views, modes, options.repeats,
      [&](int supersample) {
        return options.sources.Resolve(project, views.views[0].width, views.views[0].height, supersample);
      },
      [](const BenchRow& row) {
        std::printf("mode      %-18s %9.1f ms/frame  covered: PSNR %6.2f dB SSIM %.4f, coverage "
                    "%5.1f%%; all pixels: PSNR %6.2f dB; prepare %.0f ms\n",
                    row.mode.c_str(), row.ms_per_frame, row.mean.covered.psnr, row.mean.covered.ssim,
                    100.0 * row.mean.coverage, row.mean.all.psnr, row.prepare_ms);
        std::fflush(stdout);
      });
  MarkParetoFrontier(&rows);
  WriteTable(options.output / "tradeoff.csv", rows, WriteTradeoffCsv);
  WriteFileAtomically(options.output / "tradeoff.md",
                      [&](std::ostream& out) {
                        WriteTradeoffMarkdown(out, rows);
                        if (!skipped.empty()) out << "\nSkipped, this build lacks a flag:\n\n";
                        for (const std::string& note : skipped) out << "- " << note << '\n';
                      });
  const std::string title = "vdtm bench " + options.project.project_dir.filename().string() +
                            ": " + views.kind + ", " + std::to_string(views.views.size()) +
                            " views, " + std::to_string(std::thread::hardware_concurrency()) +
                            " cores";
  PlotWithGnuplot(options.output, "tradeoff", TradeoffGnuplotScript(rows, title, "tradeoff.png"));
  std::cout << '\n';
  WriteTradeoffMarkdown(std::cout, rows);
  std::cout.flush();

  if (options.scaling) {
    const std::vector<ScalingRow> scaling = Scaling(project, *sources, views, modes, options);
    WriteTable(options.output / "scaling.csv", scaling, WriteScalingCsv);
    WriteTable(options.output / "scaling.md", scaling, WriteScalingMarkdown);
    PlotWithGnuplot(options.output, "scaling", ScalingGnuplotScript(scaling, "vdtm bench: scaling", "scaling.png"));
    std::cout << '\n';
    WriteScalingMarkdown(std::cout, scaling);
    std::cout.flush();
  }
  std::printf("written   %s/tradeoff.{csv,md,gp,png}%s\n", options.output.string().c_str(),
              options.scaling ? ", scaling.{csv,md,gp,png}" : "");
  return 0;
}

}  // namespace

void RegisterBench(CLI::App& app, Runner* runner) {
  auto options = std::make_shared<BenchCommandOptions>();
  CLI::App* command = app.add_subcommand(
      "bench", "Time per frame against accuracy of every render mode on the same views "
               "(tradeoff.csv/md/png), and with --scaling cost against pixels and photos");
  AddProjectFlags(command, &options->project);
  AddViewFlags(command, &options->views,
               "COLMAP model of held-out views (e.g. truth/heldout/sparse/0); default "
               "leave-one-out over --sample photos");
  command->add_option("-o,--output", options->output, "Output folder")->capture_default_str();
  command->add_option("--modes", options->modes,
                      "Comma-separated mode names (default all; --list-modes shows them)");
  command->add_flag("--list-modes", options->list_modes, "Print the modes and their flags");
  command->add_option("--repeats", options->repeats, "Timed renders per view (after 1 warm-up)")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  command->add_option("--sample", options->sample,
                      "Leave-one-out: photos scored (evenly spaced; 0 = all)")
      ->capture_default_str();
  command->add_flag("--scaling", options->scaling,
                    "Also time exact and preselect against output pixels (0.25-4 MP) and photos "
                    "(12-96, synthetic captures generated under -o)");
  AddSourceFlags(command, &options->sources);
  AddMeshFlags(command, &options->mesh);
  command->callback([runner, options] { *runner = [options] { return RunBench(*options); }; });
}

}  // namespace vdtm::cli
