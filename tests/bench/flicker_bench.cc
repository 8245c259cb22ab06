// Flicker along a fly-around (issue 14, temporal coherence): on a 120-frame orbit of
// sample_project (its auto path, which orbits), the mean absolute frame-to-frame change of the
// pixels vdtm blends in two consecutive frames, minus that of the true scene's renders of the
// same frames (the scene sample_project was made from, `vdtm synth`): what the blend adds to the
// motion itself; and, more sensitive to pops, the mean frame-to-frame change of the error
// (render minus truth), which a blur steady in time does not raise; and what the cap itself adds:
// the mean frame-to-frame change of the difference to the all-photos render of the same frame
// (cap_change, worst frame), and the share of pixels where it exceeds 5/255 (popped). Compared
// in one run: all
// photos, the default pre-selection cap (20 of 24 at k = 4) and a cap of 8, each with the
// frames' photos preselected per frame and blended over the 4 frames each side, as
// `vdtm flyaround` does (video/path_photo_sets.h). Frames are 320 x 180
// (a quarter of the fly-around's 1280 x 720 on each side), colours compared sRGB-encoded in
// [0, 1], as a viewer sees them. VDTM_FLICKER_PROJECT names another capture of the same scene
// (`vdtm synth DIR --photos 96 ...`), where the cap leaves out more.
//   ./build/tests/bench/flicker_bench
//   VDTM_FLICKER_PROJECT=/tmp/c96 ./build/tests/bench/flicker_bench
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <vector>

#include <benchmark/benchmark.h>

#include "core/image.h"
#include "importers/project.h"
#include "path/auto_path.h"
#include "video/path_photo_sets.h"
#include "video/path_support.h"
#include "render_io/project_render.h"
#include "render/renderer.h"
#include "synth/scene.h"
#include "synth/shading.h"
#include "synth/view_render.h"

namespace vdtm {
namespace {

constexpr int kFrames = 120, kWidth = 320, kHeight = 180;
// A pixel whose difference to the all-photos render changes by more than this between two
// frames (in any channel, sRGB in [0, 1]: 5 of 255 levels) pops.
constexpr float kPopped = 5.0f / 255.0f;

// A rendered frame as compared: sRGB colours, and which pixels were blended.
struct ComparedFrame {
  std::vector<float> srgb;
  std::vector<bool> blended;
};

ComparedFrame Compared(const RenderResult& r) {
  ComparedFrame frame;
  frame.srgb.resize(static_cast<size_t>(kWidth) * kHeight * 3);
  frame.blended.resize(static_cast<size_t>(kWidth) * kHeight);
  for (size_t i = 0; i < frame.blended.size(); ++i) {
    frame.blended[i] = r.state[i] == PixelState::kColoured;
    for (int c = 0; c < 3; ++c) frame.srgb[3 * i + c] = LinearToSrgb(std::clamp(r.color.data[4 * i + c], 0.0f, 1.0f));
  }
  return frame;
}

// The path's frames, with their true images and their renders from all photos (rendered once
// and shared by every mode).
struct FlickerScene {
  Project project;
  std::unique_ptr<CameraPath> path;
  std::vector<PathPose> poses;
  std::vector<std::vector<float>> truth;
  std::vector<ComparedFrame> all_photos;

  FlickerScene() {
    ProjectOptions options;
    const char* dir = std::getenv("VDTM_FLICKER_PROJECT");
    options.project_dir = dir != nullptr ? dir : VDTM_SOURCE_DIR "/sample_project";
    project = LoadProject(options);
    AutoPath automatic = MakeAutoPath(project.model, ComputeBoundingBox(*project.mesh));
    path = std::move(automatic.path);
    const SynthScene scene = BuildSynthScene();
    const SynthShader shader(scene);
    for (int f = 0; f < kFrames; ++f) {
      poses.push_back(path->Frame(f, kFrames));
      const PinholeIntrinsics k = FrameIntrinsics(poses.back(), kWidth, kHeight);
      const SynthRayGrid rays = MakePinholeRayGrid(kWidth, kHeight, k.fx, k.fy, k.cx, k.cy);
      const SynthViewImages view = RenderSynthView(shader, rays, poses.back().cam_from_world, 2, 7);
      std::vector<float> srgb(view.radiance.data.size());
      for (size_t i = 0; i < srgb.size(); ++i) srgb[i] = LinearToSrgb(std::clamp(view.radiance.data[i], 0.0f, 1.0f));
      truth.push_back(std::move(srgb));
    }
    RenderOptions all;
    all.preselect = 0;
    Renderer renderer(*project.mesh, all);
    AddProjectSources(project, {}, &renderer);
    for (int f = 0; f < kFrames; ++f) {
      all_photos.push_back(
          Compared(renderer.Render(FrameIntrinsics(poses[f], kWidth, kHeight), poses[f].cam_from_world)));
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
    const int window = static_cast<int>(state.range(1));  // -1: preselection in Render
    PathPhotoSets sets(renderer, *scene.path, kFrames, kWidth, kHeight, std::max(0, window));
    RenderResult r;
    double render_change = 0.0, truth_change = 0.0, error_change = 0.0, worst_error_change = 0.0;
    double cap_change = 0.0, worst_cap_change = 0.0, popped = 0.0;
    std::vector<float> pixel_cap_change;  // per pixel and frame pair, the largest channel's
    ComparedFrame previous;
    for (int f = 0; f < kFrames; ++f) {
      const PinholeIntrinsics k = FrameIntrinsics(scene.poses[f], kWidth, kHeight);
      renderer.Render(k, scene.poses[f].cam_from_world, {}, &r,
                      window < 0 ? std::vector<float>{} : sets.Presence(f));
      ComparedFrame frame = Compared(r);
      if (f > 0) {
        double dr = 0.0, dt = 0.0, de = 0.0, da = 0.0;
        size_t n = 0, pops = 0;
        const std::vector<float>& t1 = scene.truth[f];
        const std::vector<float>& t0 = scene.truth[f - 1];
        const ComparedFrame& a1 = scene.all_photos[f];
        const ComparedFrame& a0 = scene.all_photos[f - 1];
        for (size_t i = 0; i < frame.blended.size(); ++i) {
          if (!frame.blended[i] || !previous.blended[i] || !a1.blended[i] || !a0.blended[i]) continue;
          float largest = 0.0f;
          for (int c = 0; c < 3; ++c) {
            const size_t j = 3 * i + c;
            const float r1 = frame.srgb[j], r0 = previous.srgb[j];
            dr += std::abs(r1 - r0);
            dt += std::abs(t1[j] - t0[j]);
            de += std::abs((r1 - t1[j]) - (r0 - t0[j]));
            // What the cap adds to the change: the change of the difference to all photos.
            const float d = std::abs((r1 - a1.srgb[j]) - (r0 - a0.srgb[j]));
            da += d;
            largest = std::max(largest, d);
          }
          pops += largest > kPopped;
          pixel_cap_change.push_back(largest);
          n += 3;
        }
        if (n > 0) {
          render_change += dr / n / (kFrames - 1);
          truth_change += dt / n / (kFrames - 1);
          error_change += de / n / (kFrames - 1);
          worst_error_change = std::max(worst_error_change, de / n);
          cap_change += da / n / (kFrames - 1);
          worst_cap_change = std::max(worst_cap_change, da / n);
          popped += 3.0 * pops / n / (kFrames - 1);
        }
      }
      previous = std::move(frame);
    }
    state.counters["render_change"] = render_change;
    state.counters["truth_change"] = truth_change;
    state.counters["excess"] = render_change - truth_change;
    state.counters["error_change"] = error_change;
    state.counters["worst_error_change"] = worst_error_change;
    state.counters["cap_change"] = cap_change;
    state.counters["worst_cap_change"] = worst_cap_change;
    state.counters["popped"] = popped;
    // The tail of the per-pixel changes: a pop is a large change at once.
    for (const double q : {0.999, 0.9999}) {
      const size_t at = static_cast<size_t>(q * (pixel_cap_change.size() - 1));
      std::nth_element(pixel_cap_change.begin(), pixel_cap_change.begin() + at, pixel_cap_change.end());
      state.counters[q == 0.999 ? "cap_change_p999" : "cap_change_p9999"] = pixel_cap_change[at];
    }
  }
}
// Arguments: the cap (-1 = auto: 20 at k = 4; 0 = all photos), and the window, frames each side
// (-1: no PathPhotoSets, preselection per frame).
BENCHMARK(BM_Flicker)
    ->Args({0, -1})
    ->Args({kPreselectAuto, -1})
    ->Args({kPreselectAuto, 2})
    ->Args({kPreselectAuto, kDefaultPhotoSetWindow})
    ->Args({8, -1})
    ->Args({8, 2})
    ->Args({8, kDefaultPhotoSetWindow})
    ->Args({8, 8})
    ->Iterations(1)
    ->Unit(benchmark::kSecond);

}  // namespace
}  // namespace vdtm
