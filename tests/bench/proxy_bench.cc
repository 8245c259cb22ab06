// `vdtm proxy`'s fitting (FitProxy) on the seeded synthetic building of the proxy tests: a box on
// the ground with window recesses, 8% outliers, about 10k and 100k points.
// Target: 100k points under 2 s on a 2-core machine. items_per_second is points per second.
#include <benchmark/benchmark.h>

#include "proxy/proxy_fit.h"
#include "proxy/proxy_test_scene.h"

namespace vdtm {
namespace {

void BM_FitProxy(benchmark::State& state) {
  proxy_test::SceneOptions options;
  options.target_points = static_cast<size_t>(state.range(0));
  options.rotation = glm::normalize(glm::dquat(0.9, 0.2, -0.3, 0.1));
  options.translation = {1234.5, -678.9, 42.0};
  const proxy_test::Scene scene = proxy_test::MakeScene(options);
  size_t planes = 0;
  for (auto _ : state) {
    const ProxyFit fit = FitProxy(scene.input, ProxyOptions{});
    planes = fit.primitives.size();
    benchmark::DoNotOptimize(fit.mesh.faces.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(scene.input.points.size()));
  state.counters["points"] = static_cast<double>(scene.input.points.size());
  state.counters["primitives"] = static_cast<double>(planes);
}
BENCHMARK(BM_FitProxy)->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace vdtm
