// Scoring a project's renders against ground truth: held-out views (a COLMAP model of novel
// cameras with their photographs, e.g. a synthetic capture's truth/heldout) or leave-one-out
// (each photo predicted from all the others: one renderer, the photo disabled per frame).
//
// Each view gets two scores (eval/metrics.h, on sRGB):
//   all      every pixel the truth marks valid; pixels the render left empty count as black, so
//            a method cannot win by leaving pixels empty;
//   covered  only the pixels the render covered (alpha ~ 1), with `coverage` = covered / valid
//            beside it.
// Pixels the truth marks invalid (its mask is black, or it is pure blue: thesis §6.5.2) are not
// scored at all: they are not ground truth of the surface.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/image.h"
#include "eval/metrics.h"
#include "geometry/camera.h"
#include "geometry/rigid3.h"
#include "importers/project.h"
#include "render/camera_view.h"
#include "render_io/project_render.h"
#include "render/renderer.h"

namespace vdtm {

// The output size of every evaluated view: `width` x `height` when both are > 0, else the
// camera's size times `scale`.
struct EvalSize {
  int width = 0;
  int height = 0;
  double scale = 1.0;
};

// One view to render and its ground truth at the evaluation size.
struct EvalView {
  std::string name;
  Camera camera;
  Rigid3d cam_from_world;
  std::string leave_out;  // leave-one-out: the source photo to disable; empty for none
  std::filesystem::path truth_path;
  FloatImage truth;  // linear RGB, width x height
  FloatImage valid;  // 1 channel, 1 = ground truth here
  int width = 0;
  int height = 0;
};

struct EvalViewSet {
  std::string kind;                // "held-out" or "leave-one-out"
  std::filesystem::path model_dir; // where the views' cameras came from
  std::vector<EvalView> views;
};

// The held-out model in `model_dir` as a project (its model, photographs and masks folders, as
// described for LoadHeldOutViews); throws InputError for a missing folder.
ProjectOptions HeldOutProject(const std::filesystem::path& model_dir,
                              const std::filesystem::path& images_dir);

// The photographs of the held-out model in `model_dir` (a COLMAP model folder, or a workspace
// holding sparse/0 or sparse). They are looked up in `images_dir`, or when empty in the
// workspace the model sits in: model_dir/../../images for WORKSPACE/sparse/0,
// model_dir/../images for WORKSPACE/sparse. Masks in WORKSPACE/masks
// (COLMAP's convention) are honoured. Throws InputError for a missing folder or image (naming
// the file), or a truth image whose size is not its camera's.
EvalViewSet LoadHeldOutViews(const std::filesystem::path& model_dir,
                             const std::filesystem::path& images_dir, const EvalSize& size);

// Every registered photo of `project` (or `max_views` of them, evenly spaced in model order,
// when 0 < max_views < count), each to be predicted from all the others.
EvalViewSet LoadLeaveOneOutViews(const Project& project, const EvalSize& size,
                                 size_t max_views = 0);

// The photographs of a project loaded once (8-bit sRGB or, per `precision`, half floats;
// validity, content keys), to prepare renderers of several option sets from.
struct ProjectSources {
  const Project* project = nullptr;
  std::vector<std::string> names;
  std::vector<ProjectPhoto> photos;
};
std::unique_ptr<ProjectSources> LoadProjectSources(const Project& project,
                                                   SourcePrecision precision = SourcePrecision::kAuto);

struct PreparedRenderer {
  std::unique_ptr<Renderer> renderer;
  std::vector<std::string> names;  // source order
  double prepare_ms = 0.0;         // preparing the sources (depth maps, pyramids), not loading
  // The last distorted camera's plan, made by the first view of that camera, reused by the next.
  std::unique_ptr<CameraViewPlans> plans = std::make_unique<CameraViewPlans>();
};
// Prepares every photo of `sources` for `options` (which must validate), in parallel; with
// `store`'s cache, each prepared source is written there and held within its budget.
PreparedRenderer PrepareRenderer(const TriangleMesh& mesh, const RenderOptions& options,
                                 const ProjectSources& sources, SourceStoreOptions store = {});
// A renderer of `project`'s photos through AddProjectSources: photos streamed a batch at a
// time, prepared ones read from `store`'s cache; prepare_ms is the whole of it, decoding
// included.
PreparedRenderer PrepareProjectRenderer(const Project& project, const RenderOptions& options,
                                        SourceStoreOptions store, PrepareReport* report = nullptr);

struct ViewScore {
  std::string name;
  ImageScore all;
  ImageScore covered;
  double coverage = 0.0;   // covered / valid pixels
  double render_ms = 0.0;  // median over the timed renders
};

struct EvalReport {
  std::string kind;
  std::filesystem::path model_dir;
  std::vector<ViewScore> views;
  ViewScore mean;  // name "mean"; every field the mean over the views
  double prepare_ms = 0.0;
  size_t sources = 0;
};

// Scores `rgba` (the render: linear RGB + alpha, colour 0 where empty) against the view's truth.
ViewScore ScoreRender(const FloatImage& rgba, const EvalView& view);

// Renders the view at `width` x `height` `warmup` times untimed, then `repeats` (>= 1) times
// timed; returns the last render and sets *median_ms.
ViewRender RenderTimed(const PreparedRenderer& prepared, const EvalView& view, int width,
                       int height, int warmup, int repeats, double* median_ms);

// Renders the view `warmup` times untimed, then `repeats` (>= 1) times timed; scores the last.
// `rgba_out`, when given, receives that render.
ViewScore EvaluateView(const PreparedRenderer& prepared, const EvalView& view, int warmup,
                       int repeats, FloatImage* rgba_out = nullptr);

// Every view of `views`, then the mean row.
EvalReport Evaluate(const PreparedRenderer& prepared, const EvalViewSet& views, int warmup = 0,
                    int repeats = 1);

// The mean of `views` (name "mean").
ViewScore MeanScore(const std::vector<ViewScore>& views);

// render | truth | error heat map side by side (linear RGB, 3 x width by height). The heat map
// shows 4 x the mean absolute sRGB error per pixel through a black-purple-orange-yellow ramp;
// pixels the truth marks invalid are grey.
FloatImage ComparisonImage(const FloatImage& rgba, const EvalView& view);

}  // namespace vdtm
