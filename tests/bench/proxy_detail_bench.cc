// Big proxies (issue 16): sample_project's 20-face proxy subdivided 8 times (1,310,720 faces,
// the same surface; the stand-in for a dense mesher's output) against the proxy itself. Per
// mesh: preparing the 24 photos on it (depth maps, pyramids) and the steady time per 1280x720
// frame along the held-out views; for the subdivided mesh also reduced (simplify/proxy_detail.h:
// unseen faces dropped, simplified within 0.25 photo pixels), with the reduction's own time and
// face count. Target: the reduced mesh's frame within 1.5x of the proxy's.
//
//   ./build/tests/bench/proxy_detail_bench
#include <benchmark/benchmark.h>

#include <chrono>
#include <memory>

#include "eval/evaluation.h"
#include "geometry/mesh_subdivide.h"
#include "importers/colmap/colmap_io.h"
#include "importers/project.h"
#include "simplify/proxy_detail.h"

namespace vdtm {
namespace {

const std::filesystem::path kSample = std::filesystem::path(VDTM_SOURCE_DIR) / "sample_project";

struct Inputs {
  Project project;
  std::unique_ptr<ProjectSources> sources;
  Reconstruction views;
  TriangleMesh subdivided;
};

const Inputs& GetInputs() {
  static const std::unique_ptr<Inputs> inputs = [] {
    auto in = std::make_unique<Inputs>();
    ProjectOptions options;
    options.project_dir = kSample;
    in->project = LoadProject(options);
    in->sources = LoadProjectSources(in->project);
    in->views = ReadReconstruction(kSample / "truth" / "heldout" / "sparse" / "0");
    in->subdivided = SubdivideMesh(*in->project.mesh, 8);
    return in;
  }();
  return *inputs;
}

enum class Mesh { kProxy, kSubdivided, kReduced };

void BM_Frame1280x720(benchmark::State& state, Mesh which) {
  const Inputs& in = GetInputs();
  TriangleMesh mesh = which == Mesh::kProxy ? *in.project.mesh : in.subdivided;
  ProxyDetailReport reduction;
  if (which == Mesh::kReduced) reduction = ReduceProxy(ProxyDetailOptions{}, in.project.model, {}, &mesh);
  const PreparedRenderer prepared = PrepareRenderer(mesh, RenderOptions{}, *in.sources);
  // The held-out cameras' field of view (f = 608 at 640x480) at 1280x720.
  PinholeIntrinsics k;
  k.width = 1280;
  k.height = 720;
  k.fx = k.fy = 608.0 * 720.0 / 480.0;
  k.cx = 640.0;
  k.cy = 360.0;
  RenderResult result;
  prepared.renderer->Render(k, in.views.images[0].cam_from_world, {}, &result);  // warm-up
  size_t frame = 0;
  for (auto _ : state) {
    const Image& view = in.views.images[frame++ % in.views.images.size()];
    prepared.renderer->Render(k, view.cam_from_world, {}, &result);
    benchmark::DoNotOptimize(result.color.data.data());
  }
  state.counters["faces"] = static_cast<double>(mesh.faces.size());
  state.counters["prepare_ms"] = prepared.prepare_ms;
  if (which == Mesh::kReduced) {
    state.counters["faces_before"] = static_cast<double>(reduction.faces_before);
    state.counters["unseen_dropped"] = static_cast<double>(reduction.unseen_dropped);
    state.counters["reduce_ms"] = 1000.0 * reduction.seconds;
    state.counters["error_px"] = reduction.error_pixels;
  }
}
BENCHMARK_CAPTURE(BM_Frame1280x720, proxy, Mesh::kProxy)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK_CAPTURE(BM_Frame1280x720, subdivided_all, Mesh::kSubdivided)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK_CAPTURE(BM_Frame1280x720, subdivided_reduced, Mesh::kReduced)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);

// The reduction alone (seen faces from 24 photos, then meshoptimizer), no cache.
void BM_ReduceSubdivided(benchmark::State& state) {
  const Inputs& in = GetInputs();
  ProxyDetailReport report;
  for (auto _ : state) {
    TriangleMesh mesh = in.subdivided;
    report = ReduceProxy(ProxyDetailOptions{}, in.project.model, {}, &mesh);
  }
  state.counters["faces_before"] = static_cast<double>(report.faces_before);
  state.counters["unseen_dropped"] = static_cast<double>(report.unseen_dropped);
  state.counters["faces_after"] = static_cast<double>(report.faces_after);
  state.counters["error_px"] = report.error_pixels;
}
BENCHMARK(BM_ReduceSubdivided)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);

}  // namespace
}  // namespace vdtm
