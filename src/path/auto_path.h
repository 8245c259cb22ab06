// The default fly-around (`--path auto`): a path that stays where the photographs can show the
// scene. Most buildings are photographed from one side; a full circle around such a capture
// spends half its frames behind the façade, where no photo looks.
//
// The test: the cameras' azimuths around the subject (the point their optical axes converge on,
// about the scene's up direction). When no gap between neighbouring azimuths is wider than
// kMaxOrbitGapDeg, the cameras surround the subject and the path is the orbit (camera_path.h).
// Otherwise it is an arc over the azimuths the photos span, there and back with a cosine ease
// (so the video loops and turns smoothly at the ends), at the photos' distance from the axis and
// height, both smoothed over azimuth, looking at the subject with the photos' median field of
// view. A view in the middle of a gap of kMaxOrbitGapDeg is half of it, 30 degrees, from the
// nearest photo: the angle view_support.h counts as seen well.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "geometry/mesh.h"
#include "path/camera_path.h"
#include "scene/reconstruction.h"

namespace vdtm {

inline constexpr double kMaxOrbitGapDeg = 60.0;

struct AngularCoverage {
  glm::dvec3 look_at{0.0}, up{0.0, 0.0, 1.0};
  // The cameras' azimuths around look_at (radians, OrbitPath::AngleOf's convention), sorted.
  std::vector<double> azimuths;
  double largest_gap_deg = 360.0;  // between neighbouring azimuths, across +-180 included
  double span_deg = 0.0;           // 360 - largest_gap_deg: the arc the cameras cover
  double span_begin = 0.0;         // azimuth (radians) where that arc starts, counter-clockwise
  bool surrounds = false;          // largest_gap_deg <= kMaxOrbitGapDeg
};

// Needs at least one registered image (InputError otherwise).
AngularCoverage AnalyzeAngularCoverage(const Reconstruction& model, const BoundingBox& scene_box);

// The arc of the auto path: from azimuth `begin` over `span` radians (counter-clockwise) at t = 1/2
// and back at t = 1, the camera `radius(angle)` from the axis and `height(angle)` above look_at.
class ArcPath : public CameraPath {
 public:
  struct Sample {
    double angle = 0.0;  // radians from `begin`, in [0, span]
    double radius = 0.0, height = 0.0;
  };
  // `samples`: the profile at increasing angles (at least one), interpolated linearly.
  ArcPath(const glm::dvec3& look_at, const glm::dvec3& up, double begin, double span,
          std::vector<Sample> samples, double vertical_fov_deg);
  PathPose At(double t) const override;
  bool closed() const override { return true; }
  double span() const { return span_; }

 private:
  OrbitPath ring_;  // the axis and azimuth convention
  double begin_, span_, vertical_fov_deg_;
  std::vector<Sample> samples_;
};

struct AutoPath {
  std::unique_ptr<CameraPath> path;
  AngularCoverage coverage;
  std::string description;  // one line: which path and why
};

// The orbit (MakeOrbitPath) when the cameras surround the subject, else the arc.
AutoPath MakeAutoPath(const Reconstruction& model, const BoundingBox& scene_box);

// The path `spec` names (`vdtm flyaround --path`): "auto" (MakeAutoPath; *description says what
// it chose, else it is left alone), "orbit", "photos", or a keyframe file FILE.json
// (ReadKeyframesJson). *identity tells the path apart in a frames folder's manifest: the name,
// or "file:" and the file's text. InputError for any other spec or an unreadable file.
std::unique_ptr<CameraPath> MakeNamedPath(const std::string& spec, const Reconstruction& model,
                                          const BoundingBox& scene_box, std::string* identity,
                                          std::string* description);

}  // namespace vdtm
