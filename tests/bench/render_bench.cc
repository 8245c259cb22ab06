// Render speed (issue 4): preparation time per source photo (target <= 50 ms per 1 MP) and the
// steady time per 1280x720 frame from 24 photos with k = 4 (target <= 40 ms). The scene is built
// in memory (render_test_util.h): a box proxy whose faces fill the whole frame, photographed by
// 24 cameras on two rings, so every output pixel runs the full per-pixel loop.
// The cheaper modes (issue 6): frame time per weighting (pixel, vertex, face, subdivided), per
// supersampling factor, and against the number of photos (24 vs 96, smaller photos) with and
// without per-frame pre-selection (target: <= 1.2x from 24 to 96 with it).
#include <benchmark/benchmark.h>

#include "geometry/camera.h"
#include "render/render_test_util.h"
#include "render/renderer.h"

namespace vdtm {
namespace {

constexpr int kPhotoW = 1152, kPhotoH = 864;  // ~1 MP

Camera PhotoCamera(CameraModelId model) {
  Camera camera;
  camera.camera_id = 1;
  camera.model = model;
  camera.width = kPhotoW;
  camera.height = kPhotoH;
  if (model == CameraModelId::kSimpleRadial) {
    camera.params = {900.0, kPhotoW / 2.0, kPhotoH / 2.0, -0.05};
  } else {
    camera.params = {900.0, 900.0, kPhotoW / 2.0, kPhotoH / 2.0};
  }
  return camera;
}

struct BenchScene {
  TriangleMesh mesh = testing::MakeBox({-2, -1.5, -2}, {2, 1.5, 2});
  Camera camera = PhotoCamera(CameraModelId::kPinhole);
  std::vector<Rigid3d> poses;
  std::vector<FloatImage> photos;

  // `count` photos on two rings; `scale` < 1 shrinks them (same field of view).
  explicit BenchScene(int count = 24, double scale = 1.0) {
    if (scale != 1.0) {
      const PinholeIntrinsics k = IdealPinholeOf(camera).Resized(
          static_cast<int>(kPhotoW * scale), static_cast<int>(kPhotoH * scale));
      camera.width = k.width;
      camera.height = k.height;
      camera.params = {k.fx, k.fy, k.cx, k.cy};
    }
    for (const auto& ring : {testing::RingOfCameras(count / 2, 7.0, -1.5),
                             testing::RingOfCameras(count - count / 2, 6.0, -4.0, 0.26)}) {
      poses.insert(poses.end(), ring.begin(), ring.end());
    }
    for (const Rigid3d& pose : poses) {
      photos.push_back(testing::RenderPhoto(mesh, IdealPinholeOf(camera), pose, 0.5));
    }
  }

  Renderer MakeRenderer(const RenderOptions& options) const {
    Renderer renderer(mesh, options);
    std::vector<Renderer::SourceInput> inputs;
    for (size_t i = 0; i < poses.size(); ++i) {
      inputs.push_back({"p", &camera, poses[i], &photos[i], nullptr});
    }
    renderer.AddSources(inputs);
    return renderer;
  }
};

const BenchScene& Scene() {
  static const BenchScene scene;
  return scene;
}

// The steady time of one 1280x720 frame (buffers allocated once, before the loop).
void TimeFrames(benchmark::State& state, const Renderer& renderer) {
  const PinholeIntrinsics k{800.0, 800.0, 640.0, 360.0, 1280, 720};
  const Rigid3d pose = LookAt({1.0, -1.0, -4.2}, {0, 0, 0}, {0, -1, 0});
  RenderResult r;
  renderer.Render(k, pose, {}, &r);
  for (auto _ : state) {
    renderer.Render(k, pose, {}, &r);
    benchmark::DoNotOptimize(r.color.data.data());
  }
  state.counters["photos"] = static_cast<double>(renderer.sources().size());
}

void BM_PrepareSource1MP(benchmark::State& state) {
  const BenchScene& scene = Scene();
  const LocalFrame frame = LocalFrameFor(scene.mesh);
  const LocalMesh mesh = LocalMesh::Make(scene.mesh, frame);
  const FloatImage validity(kPhotoW, kPhotoH, 1, 1.0f);
  for (auto _ : state) {
    SourceView view = PrepareSourceView("p", scene.camera, scene.poses[0], scene.photos[0],
                                        &validity, nullptr, mesh, frame, SourceViewOptions{});
    benchmark::DoNotOptimize(view.color[0].texels.data());
  }
  state.counters["MP"] = kPhotoW * kPhotoH / 1e6;
}
BENCHMARK(BM_PrepareSource1MP)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

void BM_PrepareSource1MPDistorted(benchmark::State& state) {
  // SIMPLE_RADIAL: resampled to the ideal pinhole through the map (built once per camera).
  const BenchScene& scene = Scene();
  const Camera camera = PhotoCamera(CameraModelId::kSimpleRadial);
  const LocalFrame frame = LocalFrameFor(scene.mesh);
  const LocalMesh mesh = LocalMesh::Make(scene.mesh, frame);
  const UndistortionMap map = UndistortionMap::Make(camera);
  const FloatImage validity(kPhotoW, kPhotoH, 1, 1.0f);
  for (auto _ : state) {
    SourceView view = PrepareSourceView("p", camera, scene.poses[0], scene.photos[0], &validity,
                                        &map, mesh, frame, SourceViewOptions{});
    benchmark::DoNotOptimize(view.color[0].texels.data());
  }
}
BENCHMARK(BM_PrepareSource1MPDistorted)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

void BM_UndistortionMap1MP(benchmark::State& state) {
  const Camera camera = PhotoCamera(CameraModelId::kSimpleRadial);
  for (auto _ : state) {
    UndistortionMap map = UndistortionMap::Make(camera);
    benchmark::DoNotOptimize(map.map_x.data());
  }
}
BENCHMARK(BM_UndistortionMap1MP)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

void BM_GBuffer1280x720(benchmark::State& state) {
  const BenchScene& scene = Scene();
  const LocalFrame frame = LocalFrameFor(scene.mesh);
  const LocalMesh mesh = LocalMesh::Make(scene.mesh, frame);
  const PinholeIntrinsics k{800.0, 800.0, 640.0, 360.0, 1280, 720};
  const ViewCamera view = ViewCamera::Make(k, LookAt({1.0, -1.0, -4.2}, {0, 0, 0}, {0, -1, 0}), frame);
  GBuffer g;
  for (auto _ : state) {
    Rasterize(mesh, view, GBufferContents::kFull, &g);
    benchmark::DoNotOptimize(g.depth.data());
  }
}
BENCHMARK(BM_GBuffer1280x720)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

void BM_Frame1280x720From24Photos(benchmark::State& state) {
  const BenchScene& scene = Scene();
  RenderOptions options;
  options.k = static_cast<int>(state.range(0));
  options.fill_holes = true;
  Renderer renderer(scene.mesh, options);
  std::vector<Renderer::SourceInput> inputs;
  for (size_t i = 0; i < scene.poses.size(); ++i) {
    inputs.push_back({"p", &scene.camera, scene.poses[i], &scene.photos[i], nullptr});
  }
  renderer.AddSources(inputs);
  const PinholeIntrinsics k{800.0, 800.0, 640.0, 360.0, 1280, 720};
  const Rigid3d pose = LookAt({1.0, -1.0, -4.2}, {0, 0, 0}, {0, -1, 0});
  RenderResult r;
  renderer.Render(k, pose, {}, &r);  // steady state: buffers allocated once
  for (auto _ : state) {
    renderer.Render(k, pose, {}, &r);
    benchmark::DoNotOptimize(r.color.data.data());
  }
  const double covered = static_cast<double>(r.gbuffer.CoveredCount()) / (1280.0 * 720.0);
  state.counters["covered"] = covered;
  state.counters["photos"] = static_cast<double>(scene.poses.size());
}
BENCHMARK(BM_Frame1280x720From24Photos)->Arg(4)->Arg(1)->Arg(8)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

// Arg: WeightMode (0 pixel, 1 vertex, 2 face, 3 subdivided N = 4); all 24 photos (no
// pre-selection), so the weighting alone differs.
void BM_FrameWeights(benchmark::State& state) {
  RenderOptions options;
  options.weights = static_cast<WeightMode>(state.range(0));
  options.preselect = 0;
  TimeFrames(state, Scene().MakeRenderer(options));
}
BENCHMARK(BM_FrameWeights)->DenseRange(0, 3)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

// Arg: the bits sources keep (SourceViewOptions::Precision: 8, or 16 = half floats, as 16-bit
// and EXR photos are stored); all 24 photos, so only the texel format differs.
void BM_FrameSourcePrecision(benchmark::State& state) {
  RenderOptions options;
  options.source.precision = static_cast<SourceViewOptions::Precision>(state.range(0));
  options.preselect = 0;
  TimeFrames(state, Scene().MakeRenderer(options));
}
BENCHMARK(BM_FrameSourcePrecision)->Arg(8)->Arg(16)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

// Arg: the supersampling factor (the frame is rendered at s^2 times the pixels).
void BM_FrameSupersample(benchmark::State& state) {
  RenderOptions options;
  options.supersample = static_cast<int>(state.range(0));
  options.preselect = 0;
  TimeFrames(state, Scene().MakeRenderer(options));
}
BENCHMARK(BM_FrameSupersample)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

// Args: photos (24 or 96, 576x432 each to bound memory), pre-selection cap (0 = off, -1 = auto).
void BM_FramePhotos(benchmark::State& state) {
  const int count = static_cast<int>(state.range(0));
  static const BenchScene photos24(24, 0.5), photos96(96, 0.5);
  RenderOptions options;
  options.preselect = static_cast<int>(state.range(1));
  TimeFrames(state, (count == 96 ? photos96 : photos24).MakeRenderer(options));
  state.counters["cap"] = options.PreselectCap();
}
BENCHMARK(BM_FramePhotos)->Args({24, 0})->Args({96, 0})->Args({24, kPreselectAuto})->Args({96, kPreselectAuto})->Args({24, 8})->Args({96, 8})->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

}  // namespace
}  // namespace vdtm
