#include "eval/bench_run.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/run_program.h"
#include "synth/synth.h"

namespace vdtm {
namespace {

namespace fs = std::filesystem;

// Mean over `views` of the median frame time at width x height (0: the view's own size).
double TimeViews(const PreparedRenderer& prepared, const std::vector<EvalView>& views, int width,
                 int height, int repeats) {
  double total = 0.0;
  for (const EvalView& view : views) {
    double ms = 0.0;
    RenderTimed(prepared, view, width > 0 ? width : view.width, height > 0 ? height : view.height,
                1, repeats, &ms);
    total += ms;
  }
  return total / views.size();
}

}  // namespace

std::vector<BenchRow> RunBenchModes(const TriangleMesh& mesh, const ProjectSources& sources,
                                    const EvalViewSet& views, const std::vector<BenchRunMode>& modes,
                                    int repeats, const std::function<SourceStoreOptions(int)>& store,
                                    const std::function<void(const BenchRow&)>& on_row) {
  std::vector<BenchRow> rows;
  for (const BenchRunMode& mode : modes) {
    const PreparedRenderer prepared = PrepareRenderer(mesh, mode.options, sources, store(mode.options.supersample));
    std::vector<ViewScore> scores;
    for (const EvalView& view : views.views) scores.push_back(EvaluateView(prepared, view, 1, repeats));
    BenchRow row;
    row.mode = mode.mode.name;
    row.flags = mode.mode.flags;
    row.mean = MeanScore(scores);
    row.ms_per_frame = MeanScore(scores).render_ms;
    row.prepare_ms = prepared.prepare_ms;
    if (on_row) on_row(row);
    rows.push_back(std::move(row));
  }
  return rows;
}

std::vector<ScalingRow> RunScalingExperiment(const TriangleMesh& mesh, const ProjectSources& sources,
                                             const EvalViewSet& views, const std::vector<BenchRunMode>& modes,
                                             int repeats, const fs::path& captures_dir,
                                             const std::function<void(const ScalingRow&)>& on_row) {
  std::vector<ScalingRow> rows;
  // Output pixels: up to 3 of the views, at 0.25 to 4 MP with the first view's aspect.
  const std::vector<EvalView> few(views.views.begin(),
                                  views.views.begin() + std::min<size_t>(3, views.views.size()));
  const double aspect = static_cast<double>(few[0].width) / few[0].height;
  for (const BenchRunMode& mode : modes) {
    const PreparedRenderer prepared = PrepareRenderer(mesh, mode.options, sources);
    for (double mp : {0.25, 0.5, 1.0, 2.0, 4.0}) {
      ScalingRow row{"pixels", mode.mode.name, static_cast<int>(sources.names.size()), 0, 0};
      row.width = static_cast<int>(std::lround(std::sqrt(mp * 1e6 * aspect)));
      row.height = static_cast<int>(std::lround(row.width / aspect));
      row.ms_per_frame = TimeViews(prepared, few, row.width, row.height, repeats);
      row.prepare_ms = prepared.prepare_ms;
      if (on_row) on_row(row);
      rows.push_back(row);
    }
  }
  // Photos: synthetic captures of 12 to 96 photos, their held-out views at 320x240.
  const fs::path& captures = captures_dir;
  std::error_code ignored;
  fs::remove_all(captures, ignored);
  for (int photos : {12, 24, 48, 96}) {
    SynthOptions synth;
    synth.num_photos = photos;
    synth.width = 320;
    synth.height = 240;
    synth.samples = 1;
    synth.num_heldout = 3;
    const fs::path dir = captures / ("photos_" + std::to_string(photos));
    GenerateSyntheticCapture(synth, dir);
    ProjectOptions capture_options;
    capture_options.project_dir = dir;
    const Project capture = LoadProject(capture_options);
    const std::unique_ptr<ProjectSources> capture_sources = LoadProjectSources(capture);
    const EvalViewSet heldout = LoadHeldOutViews(dir / "truth/heldout/sparse/0", {}, EvalSize{});
    for (const BenchRunMode& mode : modes) {
      const PreparedRenderer prepared =
          PrepareRenderer(*capture.mesh, mode.options, *capture_sources);
      ScalingRow row{"photos", mode.mode.name, photos, synth.width, synth.height};
      row.ms_per_frame = TimeViews(prepared, heldout.views, 0, 0, repeats);
      row.prepare_ms = prepared.prepare_ms;
      if (on_row) on_row(row);
      rows.push_back(row);
    }
  }
  fs::remove_all(captures, ignored);
  return rows;
}

void RequireGnuplot(const fs::path& dir) {
  const fs::path log = dir / ".gnuplot_version.log";
  const int status = RunProgram("gnuplot", {"--version"}, log);
  std::error_code ignored;
  fs::remove(log, ignored);
  if (status != 0) {
    throw InputError("gnuplot", "not found: vdtm bench draws its plots with gnuplot (Debian "
                                "package gnuplot-nox; cmake/setup.sh installs it)");
  }
}

void PlotWithGnuplot(const fs::path& dir, const std::string& stem, const std::string& script) {
  const fs::path gp = dir / (stem + ".gp");
  WriteFileAtomically(gp, [&](std::ostream& out) { out << script; });
  AtomicOutput png(dir / (stem + ".png"));
  const fs::path log = dir / (stem + ".gnuplot.log");
  const int status = RunProgram(
      "gnuplot", {"-e", "outfile='" + png.temp_path().string() + "'", gp.string()}, log);
  if (status != 0) {
    throw InputError(gp.string(), status < 0 ? "cannot run gnuplot (Debian package gnuplot-nox)"
                                             : "gnuplot failed (exit " + std::to_string(status) +
                                                   "); see " + log.string());
  }
  png.Commit();
  std::error_code ignored;
  fs::remove(log, ignored);
}

}  // namespace vdtm
