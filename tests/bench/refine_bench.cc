// Refinement speed (issue 5): 24 photos of ~1 MP (1152 x 864) from the synthetic capture with
// pose noise 0.5 deg / 1 % of the scene size, poses only, default options; target <= 20 s. The
// capture is generated once (cached under the system temporary folder); the photos are loaded
// before timing, as `vdtm refine` loads them before refining. Counters report the median
// rotation and centre errors against the truth before and after, after a similarity alignment
// and in the truth's own frame (the proxy's: *_unaligned).
#include <benchmark/benchmark.h>

#include <filesystem>
#include <fstream>

#include "importers/project.h"
#include "refine/refine.h"
#include "refine/similarity.h"
#include "render_io/project_render.h"
#include "synth/synth.h"

namespace vdtm {
namespace {

namespace fs = std::filesystem;

struct BenchCapture {
  Project project;
  Reconstruction truth;
  std::vector<ProjectPhoto> loaded;
  std::vector<RefinePhoto> photos;

  BenchCapture() {
    const fs::path dir = fs::temp_directory_path() / "vdtm_refine_bench_capture";
    if (!fs::exists(dir / "done")) {
      fs::remove_all(dir);
      SynthOptions options;
      options.num_photos = 24;
      options.width = 1152;
      options.height = 864;
      options.samples = 1;
      options.num_heldout = 1;
      options.pose_noise_deg = 0.5;
      options.pose_noise_frac = 0.01;
      GenerateSyntheticCapture(options, dir);
      std::ofstream(dir / "done") << "ok\n";
    }
    ProjectOptions project_options;
    project_options.project_dir = dir;
    project = LoadProject(project_options);
    truth = ReadReconstruction(dir / "truth" / "sparse" / "0");
    loaded = LoadProjectPhotos(project, {});
    for (const ProjectPhoto& p : loaded) photos.push_back({&p.photo, &p.validity});
  }
};

const BenchCapture& Capture() {
  static const BenchCapture capture;
  return capture;
}

void BM_Refine24Photos1MP(benchmark::State& state) {
  const BenchCapture& c = Capture();
  Reconstruction refined;
  RefineReport report;
  for (auto _ : state) {
    report = RefineReconstruction(c.project.model, &*c.project.mesh, c.photos, RefineOptions{},
                                  &refined, nullptr);
  }
  const PoseComparison before = ComparePoses(c.project.model, c.truth);
  const PoseComparison after = ComparePoses(refined, c.truth);
  state.counters["rot_before_deg"] = before.median_rotation_deg;
  state.counters["rot_after_deg"] = after.median_rotation_deg;
  state.counters["centre_before"] = before.median_center_error;
  state.counters["centre_after"] = after.median_center_error;
  // In the truth's own frame, the proxy's (no alignment): what rendering sees.
  const PoseComparison before_as_given = ComparePoses(c.project.model, c.truth, PoseFrame::kAsGiven);
  const PoseComparison as_given = ComparePoses(refined, c.truth, PoseFrame::kAsGiven);
  state.counters["rot_before_unaligned_deg"] = before_as_given.median_rotation_deg;
  state.counters["rot_after_unaligned_deg"] = as_given.median_rotation_deg;
  state.counters["centre_before_unaligned"] = before_as_given.median_center_error;
  state.counters["centre_after_unaligned"] = as_given.median_center_error;
  state.counters["samples"] = static_cast<double>(report.samples);
  state.counters["seconds"] = report.seconds;
}
BENCHMARK(BM_Refine24Photos1MP)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace
}  // namespace vdtm
