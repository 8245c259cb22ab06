// Running the speed/accuracy benchmark (`vdtm bench`; the tables are bench.h's): each mode
// renders and scores the same views, and the scaling experiment times two modes against output
// pixels and against the number of photos (synthetic captures). The plots are drawn by gnuplot.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "eval/bench.h"
#include "eval/evaluation.h"
#include "render/source_store.h"

namespace vdtm {

// A mode with the render options its flags select.
struct BenchRunMode {
  BenchMode mode;
  RenderOptions options;
};

// One row per mode: the mean over `views` of each view's score and median render time over
// `repeats` timed renders after one warm-up. `store` gives the source store's options for a
// mode's supersampling; `on_row` (when set) hears each row as it is done. Pareto not marked.
std::vector<BenchRow> RunBenchModes(const TriangleMesh& mesh, const ProjectSources& sources,
                                    const EvalViewSet& views, const std::vector<BenchRunMode>& modes,
                                    int repeats, const std::function<SourceStoreOptions(int)>& store,
                                    const std::function<void(const BenchRow&)>& on_row = {});

// Frame time of each of `modes` against output pixels (up to 3 of `views` at 0.25 to 4 MP, the
// first view's aspect) and against photos (synthetic captures of 12 to 96 photos at 320x240,
// generated in `captures_dir` and removed after). `on_row` hears each row as it is done.
std::vector<ScalingRow> RunScalingExperiment(const TriangleMesh& mesh, const ProjectSources& sources,
                                             const EvalViewSet& views, const std::vector<BenchRunMode>& modes,
                                             int repeats, const std::filesystem::path& captures_dir,
                                             const std::function<void(const ScalingRow&)>& on_row = {});

// InputError unless gnuplot runs; `dir` holds its log meanwhile.
void RequireGnuplot(const std::filesystem::path& dir);
// Writes dir/<stem>.gp and runs gnuplot on it into dir/<stem>.png (atomically); InputError when
// gnuplot fails.
void PlotWithGnuplot(const std::filesystem::path& dir, const std::string& stem, const std::string& script);

}  // namespace vdtm
