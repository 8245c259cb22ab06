#include "eval/evaluation.h"

#include <algorithm>
#include <optional>
#include <cmath>
#include <exception>

#include <opencv2/imgproc.hpp>
#include <tbb/parallel_for.h>

#include "core/error.h"
#include "core/image_cv.h"
#include "core/statistics.h"
#include "core/stopwatch.h"
#include "importers/image_io.h"

namespace vdtm {
namespace {

namespace fs = std::filesystem;

// Pixels whose alpha is at least this count as covered (the rim of a resampled distorted view
// is partly transparent and mixed with black: not a covered colour).
constexpr float kCoveredAlpha = 0.999f;

void SizeView(const EvalSize& size, EvalView* view) {
  if (size.width > 0 && size.height > 0) {
    view->width = size.width;
    view->height = size.height;
  } else {
    view->width = std::max(1, static_cast<int>(std::lround(view->camera.width * size.scale)));
    view->height = std::max(1, static_cast<int>(std::lround(view->camera.height * size.scale)));
  }
}

// Reads the truth of `image` from `project`'s images (and masks) at the view's size.
void LoadTruth(const Project& project, const Image& image, EvalView* view) {
  view->truth_path = project.ImagePath(image);
  std::error_code error;
  if (!fs::is_regular_file(view->truth_path, error)) {
    throw InputError(view->truth_path.string(),
                     "truth image of view '" + image.name + "' not found");
  }
  const FloatImage photo = ReadImageLinear(view->truth_path);
  if (photo.width != static_cast<int>(view->camera.width) ||
      photo.height != static_cast<int>(view->camera.height)) {
    throw InputError(view->truth_path.string(),
                     "truth image is " + std::to_string(photo.width) + "x" +
                         std::to_string(photo.height) + "; its camera is " +
                         std::to_string(view->camera.width) + "x" +
                         std::to_string(view->camera.height));
  }
  FloatImage valid = ResizeArea(LoadValidity(project, image, photo), view->width, view->height);
  for (float& v : valid.data) v = v > 0.999f ? 1.0f : 0.0f;  // a resized mask edge is invalid
  view->truth = ResizeArea(photo, view->width, view->height);
  view->valid = std::move(valid);
}

// The views of `images` with their truth, loaded in parallel; the first error (in view order)
// is rethrown. `leave_out`: each view disables its own photo.
std::vector<EvalView> LoadViews(const Project& project, const std::vector<const Image*>& images,
                                const EvalSize& size, bool leave_out) {
  std::vector<EvalView> views(images.size());
  std::vector<std::exception_ptr> errors(images.size());
  for (size_t i = 0; i < images.size(); ++i) {
    EvalView& view = views[i];
    view.name = images[i]->name;
    view.camera = project.model.CameraOf(*images[i]);
    view.cam_from_world = images[i]->cam_from_world;
    if (leave_out) view.leave_out = view.name;
    SizeView(size, &view);
  }
  tbb::parallel_for(size_t{0}, images.size(), [&](size_t i) {
    try {
      LoadTruth(project, *images[i], &views[i]);
    } catch (...) {
      errors[i] = std::current_exception();
    }
  });
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
  return views;
}

bool IsDir(const fs::path& path) {
  std::error_code error;
  return fs::is_directory(path, error);
}

// sRGB colour of `t` in [0, 1] on a black-purple-orange-yellow ramp (after matplotlib's
// "inferno", coarsely).
void Ramp(double t, float rgb[3]) {
  static const float kStops[5][3] = {
      {0.0f, 0.0f, 0.02f}, {0.34f, 0.06f, 0.43f}, {0.73f, 0.21f, 0.33f}, {0.98f, 0.55f, 0.04f},
      {0.99f, 1.0f, 0.64f}};
  t = std::clamp(t, 0.0, 1.0) * 4.0;
  const int i = std::min(3, static_cast<int>(t));
  const float f = static_cast<float>(t - i);
  for (int c = 0; c < 3; ++c) rgb[c] = kStops[i][c] * (1.0f - f) + kStops[i + 1][c] * f;
}

}  // namespace

ProjectOptions HeldOutProject(const fs::path& model_dir, const fs::path& images_dir) {
  if (!IsDir(model_dir)) {
    throw InputError(model_dir.string(), "--views names a folder that does not exist");
  }
  if (!images_dir.empty() && !IsDir(images_dir)) {
    throw InputError(images_dir.string(), "--views-images names a folder that does not exist");
  }
  // The workspace holding the model: WORKSPACE/sparse/0 or WORKSPACE/sparse (or WORKSPACE
  // itself when it has one of those).
  fs::path model = fs::absolute(model_dir).lexically_normal();
  if (IsDir(model / "sparse" / "0")) {
    model /= "sparse/0";
  } else if (IsDir(model / "sparse")) {
    model /= "sparse";
  }
  if (model.filename().empty()) model = model.parent_path();  // a trailing '/'
  const fs::path parent = model.parent_path();
  const fs::path workspace = parent.filename() == "sparse" ? parent.parent_path() : parent;
  ProjectOptions options;
  options.project_dir = workspace;
  options.sparse_dir = model;
  options.images_dir = images_dir.empty() ? workspace / "images" : images_dir;
  if (images_dir.empty() && !IsDir(workspace / "images")) {
    throw InputError((workspace / "images").string(),
                     "the views' images folder not found; expected the held-out photographs "
                     "beside their model (WORKSPACE/images for WORKSPACE/sparse/0), or "
                     "--views-images DIR");
  }
  return options;
}

EvalViewSet LoadHeldOutViews(const fs::path& model_dir, const fs::path& images_dir,
                             const EvalSize& size) {
  Project project = LoadProject(HeldOutProject(model_dir, images_dir));
  project.mesh.reset();

  EvalViewSet set;
  set.kind = "held-out";
  set.model_dir = model_dir;
  if (project.model.images.empty()) {
    throw InputError(model_dir.string(), "the views' model has no registered images");
  }
  std::vector<const Image*> images;
  for (const Image& image : project.model.images) images.push_back(&image);
  set.views = LoadViews(project, images, size, false);
  return set;
}

EvalViewSet LoadLeaveOneOutViews(const Project& project, const EvalSize& size, size_t max_views) {
  EvalViewSet set;
  set.kind = "leave-one-out";
  set.model_dir = project.paths.sparse_dir;
  const size_t count = project.model.images.size();
  if (count < 2) {
    throw InputError(project.paths.sparse_dir.string(),
                     "leave-one-out needs at least 2 registered photos");
  }
  const size_t n = max_views > 0 && max_views < count ? max_views : count;
  std::vector<const Image*> images;
  for (size_t j = 0; j < n; ++j) images.push_back(&project.model.images[j * count / n]);
  set.views = LoadViews(project, images, size, true);
  return set;
}

std::unique_ptr<ProjectSources> LoadProjectSources(const Project& project, SourcePrecision precision) {
  auto sources = std::make_unique<ProjectSources>();
  sources->project = &project;
  sources->photos = LoadProjectPhotos(project, {}, precision);
  for (const ProjectPhoto& p : sources->photos) sources->names.push_back(p.image->name);
  return sources;
}

PreparedRenderer PrepareRenderer(const TriangleMesh& mesh, const RenderOptions& options,
                                 const ProjectSources& sources, SourceStoreOptions store) {
  PreparedRenderer prepared;
  const Stopwatch stopwatch;
  prepared.renderer = std::make_unique<Renderer>(mesh, options, std::move(store));
  Renderer& renderer = *prepared.renderer;
  const size_t n = sources.photos.size();
  std::vector<SourceView> views(n);
  std::vector<SourceKey> keys;
  // PrepareSource aborts only on broken invariants; nothing throws out of the region.
  tbb::parallel_for(size_t{0}, n, [&](size_t i) {
    const ProjectPhoto& p = sources.photos[i];
    views[i] = PrepareProjectPhoto(renderer, *sources.project, p);
  });
  for (size_t i = 0; i < n; ++i) {
    const ProjectPhoto& p = sources.photos[i];
    std::optional<SourceKey> key;
    if (renderer.store().has_cache()) {
      key = SourceKeyOf(renderer, p.content, sources.project->model.CameraOf(*p.image),
                        p.image->cam_from_world);
    }
    if (key) keys.push_back(*key);
    renderer.AddPreparedSource(std::move(views[i]), key);
  }
  renderer.CompensateExposure(keys);
  prepared.prepare_ms = stopwatch.Milliseconds();
  prepared.names = sources.names;
  return prepared;
}

PreparedRenderer PrepareProjectRenderer(const Project& project, const RenderOptions& options,
                                        SourceStoreOptions store, PrepareReport* report) {
  VDTM_CHECK(project.mesh.has_value());
  PreparedRenderer prepared;
  const Stopwatch stopwatch;
  prepared.renderer = std::make_unique<Renderer>(*project.mesh, options, std::move(store));
  PrepareReport r = AddProjectSources(project, {}, prepared.renderer.get());
  prepared.prepare_ms = stopwatch.Milliseconds();
  prepared.names = r.names;
  if (report != nullptr) *report = std::move(r);
  return prepared;
}

ViewScore ScoreRender(const FloatImage& rgba, const EvalView& view) {
  VDTM_CHECK(rgba.width == view.width && rgba.height == view.height && rgba.channels == 4);
  FloatImage covered(view.width, view.height, 1);
  size_t valid = 0, both = 0;
  for (int y = 0; y < view.height; ++y) {
    for (int x = 0; x < view.width; ++x) {
      const bool v = view.valid.at(x, y) > 0.5f;
      const bool c = v && rgba.at(x, y, 3) >= kCoveredAlpha;
      valid += v;
      both += c;
      covered.at(x, y) = c ? 1.0f : 0.0f;
    }
  }
  ViewScore score;
  score.name = view.name;
  // The colour is 0 where the render is empty (and premultiplied at resampled rims), so the
  // RGB channels as they are are the render over black.
  score.all = CompareImages(rgba, view.truth, &view.valid);
  score.covered = CompareImages(rgba, view.truth, &covered);
  score.coverage = valid ? static_cast<double>(both) / valid : 0.0;
  return score;
}

ViewRender RenderTimed(const PreparedRenderer& prepared, const EvalView& view, int width,
                       int height, int warmup, int repeats, double* median_ms) {
  VDTM_CHECK(repeats >= 1 && warmup >= 0);
  std::vector<bool> enabled;
  if (!view.leave_out.empty()) {
    enabled.assign(prepared.names.size(), true);
    for (size_t i = 0; i < prepared.names.size(); ++i) {
      if (prepared.names[i] == view.leave_out) enabled[i] = false;
    }
  }
  ViewRender frame;
  std::vector<double> ms;
  for (int i = 0; i < warmup + repeats; ++i) {
    const Stopwatch stopwatch;
    frame = RenderCameraView(*prepared.renderer, view.camera, view.cam_from_world, width, height,
                             enabled, prepared.plans.get());
    if (i >= warmup) ms.push_back(stopwatch.Milliseconds());
  }
  *median_ms = Median(ms);
  return frame;
}

ViewScore EvaluateView(const PreparedRenderer& prepared, const EvalView& view, int warmup,
                       int repeats, FloatImage* rgba_out) {
  double ms = 0.0;
  ViewRender frame = RenderTimed(prepared, view, view.width, view.height, warmup, repeats, &ms);
  if (!frame.environment.data.empty()) {
    // `--background environment`: the all-pixel score sees the render over the environment (the
    // colour is premultiplied where alpha is fractional, 0 where empty); alpha, the coverage,
    // stays for the covered score.
    for (size_t i = 0; i + 3 < frame.rgba.data.size(); i += 4) {
      const float behind = 1.0f - frame.rgba.data[i + 3];
      for (int c = 0; c < 3; ++c) frame.rgba.data[i + c] += behind * frame.environment.data[i + c];
    }
  }
  ViewScore score = ScoreRender(frame.rgba, view);
  score.render_ms = ms;
  if (rgba_out != nullptr) *rgba_out = std::move(frame.rgba);
  return score;
}

ViewScore MeanScore(const std::vector<ViewScore>& views) {
  ViewScore mean;
  mean.name = "mean";
  if (views.empty()) return mean;
  const double n = static_cast<double>(views.size());
  for (const ViewScore& v : views) {
    mean.all.psnr += v.all.psnr / n;
    mean.all.ssim += v.all.ssim / n;
    mean.all.coverage += v.all.coverage / n;
    mean.all.pixels += v.all.pixels;
    mean.covered.psnr += v.covered.psnr / n;
    mean.covered.ssim += v.covered.ssim / n;
    mean.covered.coverage += v.covered.coverage / n;
    mean.covered.pixels += v.covered.pixels;
    mean.coverage += v.coverage / n;
    mean.render_ms += v.render_ms / n;
  }
  return mean;
}

EvalReport Evaluate(const PreparedRenderer& prepared, const EvalViewSet& views, int warmup,
                    int repeats) {
  EvalReport report;
  report.kind = views.kind;
  report.model_dir = views.model_dir;
  report.prepare_ms = prepared.prepare_ms;
  report.sources = prepared.names.size();
  for (const EvalView& view : views.views) {
    report.views.push_back(EvaluateView(prepared, view, warmup, repeats));
  }
  report.mean = MeanScore(report.views);
  return report;
}

FloatImage ComparisonImage(const FloatImage& rgba, const EvalView& view) {
  const int w = view.width, h = view.height;
  FloatImage out(3 * w, h, 3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      double error = 0.0;
      for (int c = 0; c < 3; ++c) {
        const float r = std::clamp(rgba.at(x, y, c), 0.0f, 1.0f);
        const float t = std::clamp(view.truth.at(x, y, c), 0.0f, 1.0f);
        out.at(x, y, c) = r;
        out.at(w + x, y, c) = t;
        error += std::abs(LinearToSrgb(r) - LinearToSrgb(t)) / 3.0;
      }
      float heat[3] = {0.5f, 0.5f, 0.5f};
      if (view.valid.at(x, y) > 0.5f) Ramp(4.0 * error, heat);
      for (int c = 0; c < 3; ++c) out.at(2 * w + x, y, c) = SrgbToLinear(heat[c]);
    }
  }
  return out;
}

}  // namespace vdtm
