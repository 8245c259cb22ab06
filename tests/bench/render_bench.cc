// Render speed (issue 4): preparation time per source photo (target <= 50 ms per 1 MP) and the
// steady time per 1280x720 frame from 24 photos with k = 4 (target <= 40 ms). The scene is built
// in memory (render_test_util.h): a box proxy whose faces fill the whole frame, photographed by
// 24 cameras on two rings, so every output pixel runs the full per-pixel loop.
// The cheaper modes (issue 6): frame time per weighting (pixel, vertex, face, subdivided), per
// supersampling factor, and against the number of photos (24 vs 96, smaller photos) with and
// without per-frame pre-selection (target: <= 1.2x from 24 to 96 with it).
#include <atomic>

#include <benchmark/benchmark.h>
#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>

#include "geometry/camera.h"
#include "render/candidate.h"
#include "render/render_test_util.h"
#include "render/renderer.h"
#include "render/texels.h"
#include "render/view_geometry.h"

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

// Arg: 0 the model's inverse checked at every pixel, 1 only where the map may fold (the default).
void BM_UndistortionMap1MP(benchmark::State& state) {
  const Camera camera = PhotoCamera(CameraModelId::kSimpleRadial);
  const auto check = state.range(0) == 0 ? UndistortionMap::InverseCheck::kEveryPixel
                                         : UndistortionMap::InverseCheck::kWhereMapMayFold;
  for (auto _ : state) {
    UndistortionMap map = UndistortionMap::Make(camera, check);
    benchmark::DoNotOptimize(map.map_x.data());
  }
}
BENCHMARK(BM_UndistortionMap1MP)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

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

// The floor under the blend (issue 13): the same frame, but each covered pixel does only the
// work no blend of k photos can skip: in a fixed order over its tile's candidates (the same
// frame cull as the compositor), project, test against the depth map's face, and take a
// bilinear RGBA8 fetch, until k photos are fetched; then their mean. No ranking, no weights, no
// mip levels, no fill. Arg: k (run with k + 1 to match the blend, which fetches k + 1 photos).
void BM_BareLoop(benchmark::State& state) {
  const int k = static_cast<int>(state.range(0));
  const BenchScene& scene = Scene();
  RenderOptions options;
  options.preselect = 0;
  const Renderer renderer = scene.MakeRenderer(options);
  const PinholeIntrinsics intrinsics{800.0, 800.0, 640.0, 360.0, 1280, 720};
  const Rigid3d pose = LookAt({1.0, -1.0, -4.2}, {0, 0, 0}, {0, -1, 0});
  RenderResult r;
  renderer.Render(intrinsics, pose, {}, &r);  // makes the sources' level 0 resident
  const LocalFrame frame = LocalFrameFor(scene.mesh);
  const LocalMesh mesh = LocalMesh::Make(scene.mesh, frame);
  const ViewCamera view = ViewCamera::Make(intrinsics, pose, frame);
  std::vector<Candidate> candidates;
  std::vector<Frustum> frusta;
  for (size_t j = 0; j < renderer.sources().size(); ++j) {
    const SourceView& source = renderer.sources()[j];
    candidates.push_back(
        MakeCandidate(source, static_cast<int32_t>(j), options, source.first_resident));
    frusta.push_back(FrustumOf(candidates.back()));
  }
  GBuffer g;
  std::vector<glm::vec4> out(static_cast<size_t>(intrinsics.width) * intrinsics.height);
  std::atomic<long> lookups{0}, fetches{0};
  constexpr int kTile = 16;
  const int tiles_x = (intrinsics.width + kTile - 1) / kTile;
  const int tiles_y = (intrinsics.height + kTile - 1) / kTile;
  for (auto _ : state) {
    Rasterize(mesh, view, GBufferContents::kFull, &g);
    const tbb::blocked_range2d<int> tiles(0, tiles_y, 1, 0, tiles_x, 4);
    tbb::parallel_for(tiles, [&](const tbb::blocked_range2d<int>& range) {
      const float* lut = SrgbDecodeTable();
      std::vector<int> kept;
      std::vector<int32_t> faces;
      long tile_lookups = 0, tile_fetches = 0;
      for (int ty = range.rows().begin(); ty != range.rows().end(); ++ty) {
        for (int tx = range.cols().begin(); tx != range.cols().end(); ++tx) {
          const int x0 = tx * kTile, y0 = ty * kTile;
          const int x1 = std::min(g.width, x0 + kTile), y1 = std::min(g.height, y0 + kTile);
          glm::vec3 lo(INFINITY), hi(-INFINITY);
          faces.clear();
          for (int y = y0; y < y1; ++y) {
            for (int x = x0; x < x1; ++x) {
              const size_t i = g.Index(x, y);
              if (!g.Covered(i)) continue;
              lo = glm::min(lo, g.position[i]);
              hi = glm::max(hi, g.position[i]);
              if (std::find(faces.begin(), faces.end(), g.face_id[i]) == faces.end()) {
                faces.push_back(g.face_id[i]);
              }
            }
          }
          // The compositor's culls: the tile's box in the photo's frame, and a tile face seen
          // from the virtual camera's side.
          kept.clear();
          for (size_t j = 0; j < candidates.size(); ++j) {
            bool same_side = false;
            for (int32_t f : faces) {
              const glm::vec3 n = mesh.face_normals[f];
              const float offset = glm::dot(n, mesh.vertices[mesh.faces[f][0]]);
              same_side |= (glm::dot(n, view.center) - offset) *
                               (glm::dot(n, candidates[j].center) - offset) > 0.0f;
            }
            if (same_side && BoxMayBeInside(frusta[j], lo, hi)) {
              kept.push_back(static_cast<int>(j));
            }
          }
          for (int y = y0; y < y1; ++y) {
            for (int x = x0; x < x1; ++x) {
              const size_t i = g.Index(x, y);
              if (!g.Covered(i)) continue;
              const glm::vec3 p = g.position[i];
              glm::vec4 sum(0.0f);
              int taken = 0;
              for (int j : kept) {
                const Candidate& c = candidates[j];
                ++tile_lookups;
                const float hz = glm::dot(glm::vec3(c.rows[2]), p) + c.rows[2].w;
                if (!(hz > 0.0f)) continue;
                const float u = (glm::dot(glm::vec3(c.rows[0]), p) + c.rows[0].w) / hz;
                const float v = (glm::dot(glm::vec3(c.rows[1]), p) + c.rows[1].w) / hz;
                if (!(u >= 0.0f && v >= 0.0f && u <= c.width && v <= c.height)) continue;
                if (SeenFaceAt(c, u, v) != g.face_id[i]) continue;
                sum += SampleLevel(c.view->color[c.first_level], u, v, lut);
                if (++taken == k) break;
              }
              tile_fetches += taken;
              out[i] = taken > 0 ? sum / static_cast<float>(taken) : glm::vec4(0.0f);
            }
          }
        }
      }
      lookups += tile_lookups;
      fetches += tile_fetches;
    });
    benchmark::DoNotOptimize(out.data());
  }
  const double covered =
      static_cast<double>(g.CoveredCount()) * static_cast<double>(state.iterations());
  state.counters["lookups_per_pixel"] = static_cast<double>(lookups.load()) / covered;
  state.counters["fetches_per_pixel"] = static_cast<double>(fetches.load()) / covered;
}
BENCHMARK(BM_BareLoop)->Arg(1)->Arg(2)->Arg(4)->Arg(5)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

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
