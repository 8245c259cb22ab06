// Flicker along a fly-around (issue 14, temporal coherence): on a 120-frame orbit of
// sample_project (its auto path, which orbits), the mean absolute frame-to-frame change of the
// pixels vdtm blends in two consecutive frames, minus that of the true scene's renders of the
// same frames (the scene sample_project was made from, `vdtm synth`): what the blend adds to the
// motion itself; and, more sensitive to pops, the mean frame-to-frame change of the error
// (render minus truth), which a blur steady in time does not raise. Compared in one run: all
// photos, the default pre-selection cap (20 of 24 at k = 4) and a cap of 8. Frames are 320 x 180
// (a quarter of the fly-around's 1280 x 720 on each side), colours compared sRGB-encoded in
// [0, 1], as a viewer sees them.
//   ./build/tests/bench/flicker_bench
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include <benchmark/benchmark.h>

#include "core/image.h"
#include "importers/project.h"
#include "path/auto_path.h"
#include "video/path_support.h"
#include "render_io/project_render.h"
#include "render/renderer.h"
#include "synth/scene.h"
#include "synth/shading.h"
#include "synth/view_render.h"

namespace vdtm {
namespace {

constexpr int kFrames = 120, kWidth = 320, kHeight = 180;

// The path's frames, with their true images (rendered once and shared by every mode).
struct FlickerScene {
  Project project;
  std::vector<PathPose> poses;
  std::vector<std::vector<float>> truth;

  FlickerScene() {
    ProjectOptions options;
    options.project_dir = VDTM_SOURCE_DIR "/sample_project";
    project = LoadProject(options);
    const AutoPath path = MakeAutoPath(project.model, ComputeBoundingBox(*project.mesh));
    const SynthScene scene = BuildSynthScene();
    const SynthShader shader(scene);
    for (int f = 0; f < kFrames; ++f) {
      poses.push_back(path.path->Frame(f, kFrames));
      const PinholeIntrinsics k = FrameIntrinsics(poses.back(), kWidth, kHeight);
      const SynthRayGrid rays = MakePinholeRayGrid(kWidth, kHeight, k.fx, k.fy, k.cx, k.cy);
      const SynthViewImages view = RenderSynthView(shader, rays, poses.back().cam_from_world, 2, 7);
      std::vector<float> srgb(view.radiance.data.size());
      for (size_t i = 0; i < srgb.size(); ++i) srgb[i] = LinearToSrgb(std::clamp(view.radiance.data[i], 0.0f, 1.0f));
      truth.push_back(std::move(srgb));
    }
  }
};

const FlickerScene& Scene() {
  static const FlickerScene scene;
  return scene;
}

void BM_Flicker(benchmark::State& state) {
  const FlickerScene& scene = Scene();
  RenderOptions options;
  options.preselect = static_cast<int>(state.range(0));  // kPreselectAuto, 0 (all) or a cap
  options.fill_holes = true;
  for (auto _ : state) {
    Renderer renderer(*scene.project.mesh, options);
    AddProjectSources(scene.project, {}, &renderer);
    double render_change = 0.0, truth_change = 0.0, error_change = 0.0, worst_error_change = 0.0;
    std::vector<float> previous;
    std::vector<bool> previous_blended;
    for (int f = 0; f < kFrames; ++f) {
      const PinholeIntrinsics k = FrameIntrinsics(scene.poses[f], kWidth, kHeight);
      const RenderResult r = renderer.Render(k, scene.poses[f].cam_from_world);
      std::vector<float> srgb(static_cast<size_t>(kWidth) * kHeight * 3);
      std::vector<bool> blended(static_cast<size_t>(kWidth) * kHeight);
      for (size_t i = 0; i < blended.size(); ++i) {
        blended[i] = r.state[i] == PixelState::kColoured;
        for (int c = 0; c < 3; ++c) srgb[3 * i + c] = LinearToSrgb(std::clamp(r.color.data[4 * i + c], 0.0f, 1.0f));
      }
      if (f > 0) {
        double dr = 0.0, dt = 0.0, de = 0.0;
        size_t n = 0;
        const std::vector<float>& t1 = scene.truth[f];
        const std::vector<float>& t0 = scene.truth[f - 1];
        for (size_t i = 0; i < blended.size(); ++i) {
          if (!blended[i] || !previous_blended[i]) continue;
          for (int c = 0; c < 3; ++c) {
            const float r1 = srgb[3 * i + c], r0 = previous[3 * i + c];
            dr += std::abs(r1 - r0);
            dt += std::abs(t1[3 * i + c] - t0[3 * i + c]);
            de += std::abs((r1 - t1[3 * i + c]) - (r0 - t0[3 * i + c]));
          }
          n += 3;
        }
        if (n > 0) {
          render_change += dr / n / (kFrames - 1);
          truth_change += dt / n / (kFrames - 1);
          error_change += de / n / (kFrames - 1);
          worst_error_change = std::max(worst_error_change, de / n);
        }
      }
      previous = std::move(srgb);
      previous_blended = std::move(blended);
    }
    state.counters["render_change"] = render_change;
    state.counters["truth_change"] = truth_change;
    state.counters["excess"] = render_change - truth_change;
    state.counters["error_change"] = error_change;
    state.counters["worst_error_change"] = worst_error_change;
  }
}
// Argument: the cap (-1 = auto: 20 at k = 4; 0 = all photos).
BENCHMARK(BM_Flicker)
    ->Arg(0)
    ->Arg(kPreselectAuto)
    ->Arg(8)
    ->Iterations(1)
    ->Unit(benchmark::kSecond);

}  // namespace
}  // namespace vdtm
