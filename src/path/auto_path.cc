#include "path/auto_path.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "core/format.h"
#include "core/numbers.h"
#include "core/statistics.h"
#include "geometry/pinhole.h"

namespace vdtm {
namespace {

constexpr double kDeg = 180.0 / kPi;

// Profile samples along the arc: enough that linear interpolation between them is smooth at any
// frame count a video uses (the Gaussian below varies over >= span / 8).
constexpr int kProfileSamples = 97;

}  // namespace

AngularCoverage AnalyzeAngularCoverage(const Reconstruction& model, const BoundingBox& scene_box) {
  if (model.images.empty()) throw InputError("model", "a camera path needs at least one registered image");
  AngularCoverage coverage;
  coverage.up = EstimateUp(model);
  coverage.look_at = EstimateLookAt(model, scene_box);
  const OrbitPath ring(coverage.look_at, coverage.up, 1.0, 0.0, 0.0, 50.0);
  for (const Image& image : model.images) coverage.azimuths.push_back(ring.AngleOf(image.CenterInWorld()));
  std::vector<double>& a = coverage.azimuths;
  std::sort(a.begin(), a.end());
  // The largest gap, the wrap-around one (last to first, through +-pi) included.
  double largest = a.front() + 2.0 * kPi - a.back();
  double gap_end = a.front();
  for (size_t i = 1; i < a.size(); ++i) {
    if (a[i] - a[i - 1] > largest) {
      largest = a[i] - a[i - 1];
      gap_end = a[i];
    }
  }
  coverage.largest_gap_deg = largest * kDeg;
  coverage.span_deg = 360.0 - coverage.largest_gap_deg;
  coverage.span_begin = gap_end;
  coverage.surrounds = coverage.largest_gap_deg <= kMaxOrbitGapDeg;
  return coverage;
}

ArcPath::ArcPath(const glm::dvec3& look_at, const glm::dvec3& up, double begin, double span,
                 std::vector<Sample> samples, double vertical_fov_deg)
    : ring_(look_at, up, 1.0, 0.0, 0.0, vertical_fov_deg),
      begin_(begin),
      span_(span),
      vertical_fov_deg_(vertical_fov_deg),
      samples_(std::move(samples)) {
  VDTM_CHECK(!samples_.empty() && span_ >= 0.0);
}

PathPose ArcPath::At(double t) const {
  // 0 -> 1 -> 0 with zero speed at both ends: the camera slows, turns and comes back.
  const double s = 0.5 * (1.0 - std::cos(2.0 * kPi * std::clamp(t, 0.0, 1.0)));
  const double angle = s * span_;
  const auto after = std::lower_bound(samples_.begin(), samples_.end(), angle,
                                      [](const Sample& sample, double x) { return sample.angle < x; });
  Sample at = after == samples_.end() ? samples_.back() : *after;
  if (after != samples_.begin() && after != samples_.end()) {
    const Sample& before = *(after - 1);
    const double w = after->angle > before.angle ? (angle - before.angle) / (after->angle - before.angle) : 0.0;
    at.radius = before.radius + w * (after->radius - before.radius);
    at.height = before.height + w * (after->height - before.height);
  }
  const glm::dvec3 center = ring_.PointAt(begin_ + angle, at.radius, at.height);
  return PathPose{LookAt(center, ring_.look_at(), ring_.up()), vertical_fov_deg_};
}

AutoPath MakeAutoPath(const Reconstruction& model, const BoundingBox& scene_box) {
  AutoPath result;
  result.coverage = AnalyzeAngularCoverage(model, scene_box);
  const AngularCoverage& c = result.coverage;
  if (c.surrounds) {
    result.path = MakeOrbitPath(model, scene_box);
    result.description =
        Format("orbit: the cameras surround the subject (largest gap between their azimuths "
               "%.0f deg <= %.0f)", c.largest_gap_deg, kMaxOrbitGapDeg);
    return result;
  }
  // Each camera's place along the arc, distance from the axis and height.
  struct Place {
    double angle, radius, height;
  };
  const OrbitPath ring(c.look_at, c.up, 1.0, 0.0, 0.0, 50.0);
  std::vector<Place> places;
  std::vector<double> steps;
  for (const Image& image : model.images) {
    const glm::dvec3 offset = image.CenterInWorld() - c.look_at;
    const double height = glm::dot(offset, c.up);
    const double angle = std::fmod(ring.AngleOf(image.CenterInWorld()) - c.span_begin + 4.0 * kPi, 2.0 * kPi);
    places.push_back({angle, glm::length(offset - height * c.up), height});
  }
  for (size_t i = 1; i < c.azimuths.size(); ++i) steps.push_back(c.azimuths[i] - c.azimuths[i - 1]);
  const double span = c.span_deg / kDeg;
  // Gaussian smoothing over azimuth: wide enough to bridge the photos' spacing (twice the median
  // step), so the camera glides instead of stepping from photo to photo.
  const double sigma = std::max({span / 8.0, steps.empty() ? 0.0 : 2.0 * UpperMedian(steps), 1e-3});
  std::vector<ArcPath::Sample> samples;
  double min_radius = 1e300, max_radius = 0.0;
  for (int i = 0; i < kProfileSamples; ++i) {
    ArcPath::Sample sample;
    sample.angle = span * i / (kProfileSamples - 1);
    double total = 0.0;
    for (const Place& p : places) {
      const double d = (p.angle - sample.angle) / sigma;
      const double w = std::exp(-0.5 * d * d);
      sample.radius += w * p.radius;
      sample.height += w * p.height;
      total += w;
    }
    if (total > 0.0) {
      sample.radius /= total;
      sample.height /= total;
    } else {  // far from every camera in sigma units: cannot happen within the span, but be exact
      sample.radius = places.front().radius;
      sample.height = places.front().height;
    }
    min_radius = std::min(min_radius, sample.radius);
    max_radius = std::max(max_radius, sample.radius);
    samples.push_back(sample);
  }
  result.path = std::make_unique<ArcPath>(c.look_at, c.up, c.span_begin, span, std::move(samples),
                                          MedianVerticalFov(model));
  result.description =
      Format("arc over the %.0f deg of azimuth the cameras span, there and back (largest gap "
             "between their azimuths %.0f deg > %.0f: they do not surround the subject), "
             "%.3g-%.3g from its axis",
             c.span_deg, c.largest_gap_deg, kMaxOrbitGapDeg, min_radius, max_radius);
  return result;
}

std::unique_ptr<CameraPath> MakeNamedPath(const std::string& spec, const Reconstruction& model,
                                          const BoundingBox& scene_box, std::string* identity,
                                          std::string* description) {
  if (spec == "auto") {
    AutoPath chosen = MakeAutoPath(model, scene_box);
    *description = chosen.description;
    *identity = "auto";
    return std::move(chosen.path);
  }
  if (spec == "orbit") {
    *identity = "orbit";
    return MakeOrbitPath(model, scene_box);
  }
  if (spec == "photos") {
    *identity = "photos";
    return MakePhotosPath(model);
  }
  const std::filesystem::path file(spec);
  if (file.extension() != ".json") {
    throw InputError("--path", "expected auto, orbit, photos or a keyframe FILE.json, got '" + spec + "'");
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string(), "cannot open camera path file");
  std::stringstream text;
  text << in.rdbuf();
  *identity = "file:" + text.str();
  std::istringstream again(text.str());
  return ReadKeyframesJson(again, file.string(), EstimateUp(model), MedianVerticalFov(model));
}

}  // namespace vdtm
