#include "path/camera_path.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>

#include <glm/gtx/quaternion.hpp>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/numbers.h"
#include "core/statistics.h"
#include "geometry/pinhole.h"

namespace vdtm {
namespace {

// Centripetal Catmull-Rom between p1 and p2 (alpha = 1/2): no cusps or self-intersections
// within a segment, whatever the spacing of the keyframes.
glm::dvec3 CatmullRom(const glm::dvec3& p0, const glm::dvec3& p1, const glm::dvec3& p2,
                      const glm::dvec3& p3, double u) {
  const auto knot = [](const glm::dvec3& a, const glm::dvec3& b) {
    return std::max(std::sqrt(glm::length(b - a)), 1e-12);
  };
  const double t0 = 0.0;
  const double t1 = t0 + knot(p0, p1);
  const double t2 = t1 + knot(p1, p2);
  const double t3 = t2 + knot(p2, p3);
  const double t = t1 + u * (t2 - t1);
  const glm::dvec3 a1 = (t1 - t) / (t1 - t0) * p0 + (t - t0) / (t1 - t0) * p1;
  const glm::dvec3 a2 = (t2 - t) / (t2 - t1) * p1 + (t - t1) / (t2 - t1) * p2;
  const glm::dvec3 a3 = (t3 - t) / (t3 - t2) * p2 + (t - t2) / (t3 - t2) * p3;
  const glm::dvec3 b1 = (t2 - t) / (t2 - t0) * a1 + (t - t0) / (t2 - t0) * a2;
  const glm::dvec3 b2 = (t3 - t) / (t3 - t1) * a2 + (t - t1) / (t3 - t1) * a3;
  return (t2 - t) / (t2 - t1) * b1 + (t - t1) / (t2 - t1) * b2;
}

glm::dquat SameHemisphere(const glm::dquat& reference, glm::dquat q) {
  if (glm::dot(reference, q) < 0.0) q = -q;
  return q;
}

glm::dvec3 Vec3(const nlohmann::json& value, const std::string& name, const std::string& what) {
  if (!value.is_array() || value.size() != 3) {
    throw InputError(name, what + " must be an array of 3 numbers");
  }
  glm::dvec3 v;
  for (int i = 0; i < 3; ++i) {
    if (!value[i].is_number()) throw InputError(name, what + " must be an array of 3 numbers");
    v[i] = value[i].get<double>();
    if (!std::isfinite(v[i])) throw InputError(name, what + " has a non-finite number");
  }
  return v;
}

}  // namespace

PinholeIntrinsics FrameIntrinsics(const PathPose& pose, int width, int height) {
  PinholeIntrinsics k;
  k.width = width;
  k.height = height;
  k.fy = 0.5 * height / std::tan(0.5 * pose.vertical_fov_deg * kPi / 180.0);
  k.fx = k.fy;
  k.cx = 0.5 * width;
  k.cy = 0.5 * height;
  return k;
}

PathPose CameraPath::Frame(int i, int n) const {
  if (n <= 1) return At(0.0);
  const double t = closed() ? static_cast<double>(i) / n : static_cast<double>(i) / (n - 1);
  return At(t);
}

KeyframePath::KeyframePath(std::vector<Keyframe> keyframes) : keyframes_(std::move(keyframes)) {
  VDTM_CHECK(keyframes_.size() >= 2);
  for (size_t i = 1; i < keyframes_.size(); ++i) {
    VDTM_CHECK(keyframes_[i].time > keyframes_[i - 1].time);
    keyframes_[i].world_from_cam =
        SameHemisphere(keyframes_[i - 1].world_from_cam, keyframes_[i].world_from_cam);
  }
}

PathPose KeyframePath::At(double t) const {
  const double begin = keyframes_.front().time;
  const double end = keyframes_.back().time;
  const double time = begin + std::clamp(t, 0.0, 1.0) * (end - begin);
  size_t i = 0;
  while (i + 2 < keyframes_.size() && keyframes_[i + 1].time <= time) ++i;
  const size_t last = keyframes_.size() - 1;
  const Keyframe& k1 = keyframes_[i];
  const Keyframe& k2 = keyframes_[i + 1];
  const Keyframe& k0 = keyframes_[i == 0 ? 0 : i - 1];
  const Keyframe& k3 = keyframes_[std::min(i + 2, last)];
  const double u = std::clamp((time - k1.time) / (k2.time - k1.time), 0.0, 1.0);

  // End segments: reflect the missing neighbour so the spline starts and ends on the keys.
  const glm::dvec3 p0 = i == 0 ? 2.0 * k1.center - k2.center : k0.center;
  const glm::dvec3 p3 = i + 1 == last ? 2.0 * k2.center - k1.center : k3.center;
  const glm::dvec3 center = CatmullRom(p0, k1.center, k2.center, p3, u);

  const glm::dquat q0 = SameHemisphere(k1.world_from_cam, k0.world_from_cam);
  const glm::dquat q3 = SameHemisphere(k2.world_from_cam, k3.world_from_cam);
  const glm::dquat s1 = glm::intermediate(q0, k1.world_from_cam, k2.world_from_cam);
  const glm::dquat s2 = glm::intermediate(k1.world_from_cam, k2.world_from_cam, q3);
  const glm::dquat world_from_cam =
      glm::normalize(glm::squad(k1.world_from_cam, k2.world_from_cam, s1, s2, u));

  PathPose pose;
  pose.cam_from_world = Rigid3d{world_from_cam, center}.Inverse();
  pose.vertical_fov_deg = k1.vertical_fov_deg + u * (k2.vertical_fov_deg - k1.vertical_fov_deg);
  return pose;
}

OrbitPath::OrbitPath(const glm::dvec3& look_at, const glm::dvec3& up, double radius, double height,
                     double start_angle, double vertical_fov_deg)
    : look_at_(look_at),
      up_(glm::normalize(up)),
      radius_(radius),
      height_(height),
      start_angle_(start_angle),
      vertical_fov_deg_(vertical_fov_deg) {
  // An orthonormal basis of the orbit plane.
  const glm::dvec3 helper = std::abs(up_.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
  axis_u_ = glm::normalize(glm::cross(up_, helper));
  axis_v_ = glm::cross(up_, axis_u_);
}

double OrbitPath::AngleOf(const glm::dvec3& point) const {
  const glm::dvec3 offset = point - look_at_;
  return std::atan2(glm::dot(offset, axis_v_), glm::dot(offset, axis_u_));
}

glm::dvec3 OrbitPath::PointAt(double angle, double radius, double height) const {
  return look_at_ + up_ * height + radius * (std::cos(angle) * axis_u_ + std::sin(angle) * axis_v_);
}

PathPose OrbitPath::At(double t) const {
  const glm::dvec3 center = PointAt(start_angle_ + 2.0 * kPi * t, radius_, height_);
  return PathPose{LookAt(center, look_at_, up_), vertical_fov_deg_};
}

glm::dvec3 EstimateUp(const Reconstruction& model) {
  glm::dvec3 sum(0.0);
  for (const Image& image : model.images) {
    sum += glm::conjugate(image.cam_from_world.rotation) * glm::dvec3(0.0, -1.0, 0.0);
  }
  if (glm::length(sum) < 1e-9) return glm::dvec3(0.0, 0.0, 1.0);
  return glm::normalize(sum);
}

glm::dvec3 EstimateLookAt(const Reconstruction& model, const BoundingBox& fallback_box) {
  // Minimise sum_i |(I - d_i d_i^T)(p - c_i)|^2: (sum_i P_i) p = sum_i P_i c_i.
  glm::dmat3 a(0.0);
  glm::dvec3 b(0.0);
  for (const Image& image : model.images) {
    const glm::dvec3 d = image.ViewDirectionInWorld();
    const glm::dmat3 projector = glm::dmat3(1.0) - glm::outerProduct(d, d);
    a += projector;
    b += projector * image.CenterInWorld();
  }
  const glm::dvec3 fallback = fallback_box.empty ? glm::dvec3(0.0) : fallback_box.Center();
  if (model.images.size() < 2) return fallback;
  // Condition: the smallest eigenvalue of A relative to its trace (parallel axes make A singular
  // along the common direction). det(A) = l1 l2 l3; tr(A)^3/27 bounds it from above.
  const double trace = a[0][0] + a[1][1] + a[2][2];
  const double det = glm::determinant(a);
  if (!(det > 1e-6 * trace * trace * trace / 27.0)) return fallback;
  const glm::dvec3 p = glm::inverse(a) * b;
  if (!fallback_box.empty) {
    // A point far outside the scene means the axes barely converge: the box centre frames better.
    const glm::dvec3 slack = 0.5 * fallback_box.Extent();
    if (glm::any(glm::lessThan(p, fallback_box.min - slack)) ||
        glm::any(glm::greaterThan(p, fallback_box.max + slack))) {
      return fallback;
    }
  }
  return p;
}

double MedianVerticalFov(const Reconstruction& model) {
  std::vector<double> fovs;
  for (const Image& image : model.images) {
    const Camera* camera = model.FindCamera(image.camera_id);
    if (camera == nullptr) continue;
    const PinholeIntrinsics k = IdealPinholeOf(*camera);
    fovs.push_back(2.0 * std::atan(0.5 * k.height / k.fy) * 180.0 / kPi);
  }
  if (fovs.empty()) return 50.0;
  return UpperMedian(std::move(fovs));
}

std::unique_ptr<OrbitPath> MakeOrbitPath(const Reconstruction& model, const BoundingBox& scene_box) {
  if (model.images.empty()) throw InputError("model", "an orbit needs at least one registered image");
  const glm::dvec3 up = EstimateUp(model);
  const glm::dvec3 look_at = EstimateLookAt(model, scene_box);
  std::vector<double> radii, heights;
  for (const Image& image : model.images) {
    const glm::dvec3 offset = image.CenterInWorld() - look_at;
    const double height = glm::dot(offset, up);
    heights.push_back(height);
    radii.push_back(glm::length(offset - height * up));
  }
  double radius = UpperMedian(radii);
  if (!(radius > 0.0)) radius = scene_box.empty ? 1.0 : scene_box.Diagonal();
  // Start where the first photo (by name) stands, so frame 0 resembles a real photo.
  const Image* first = &model.images.front();
  for (const Image& image : model.images) {
    if (image.name < first->name) first = &image;
  }
  const double start = OrbitPath(look_at, up, radius, 0.0, 0.0, 50.0).AngleOf(first->CenterInWorld());
  return std::make_unique<OrbitPath>(look_at, up, radius, UpperMedian(heights), start,
                                     MedianVerticalFov(model));
}

std::unique_ptr<KeyframePath> MakePhotosPath(const Reconstruction& model) {
  if (model.images.size() < 2) {
    throw InputError("model", "a path through the photos needs at least 2 registered images");
  }
  std::vector<const Image*> order;
  for (const Image& image : model.images) order.push_back(&image);
  std::sort(order.begin(), order.end(), [](const Image* a, const Image* b) { return a->name < b->name; });
  std::vector<Keyframe> keys;
  for (size_t i = 0; i < order.size(); ++i) {
    const Image& image = *order[i];
    const Camera& camera = model.CameraOf(image);
    const PinholeIntrinsics k = IdealPinholeOf(camera);
    Keyframe key;
    key.time = static_cast<double>(i);
    key.center = image.CenterInWorld();
    key.world_from_cam = glm::conjugate(image.cam_from_world.rotation);
    key.vertical_fov_deg = 2.0 * std::atan(0.5 * k.height / k.fy) * 180.0 / kPi;
    keys.push_back(key);
  }
  return std::make_unique<KeyframePath>(std::move(keys));
}

std::unique_ptr<KeyframePath> ReadKeyframesJson(std::istream& in, const std::string& name,
                                                const glm::dvec3& default_up, double default_fov) {
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // e.byte is 1-based; report the line, and the parser's reason without its own prefix.
    const size_t at = std::min(text.size(), e.byte > 0 ? e.byte - 1 : 0);
    const int64_t line = 1 + std::count(text.begin(), text.begin() + static_cast<long>(at), '\n');
    std::string reason = e.what();
    const size_t colon = reason.find(": ", reason.find("parse error"));
    if (colon != std::string::npos) reason = reason.substr(colon + 2);
    throw InputError(InputLocation{name, line, -1}, "not valid JSON: " + reason);
  } catch (const nlohmann::json::exception& e) {
    // A number too large for a double (1e400): the parser names the token, not where it is.
    std::string reason = e.what();
    const size_t bracket = reason.find("] ");
    if (bracket != std::string::npos) reason = reason.substr(bracket + 2);
    const size_t quote = reason.find('\'');
    const size_t end = quote == std::string::npos ? quote : reason.find('\'', quote + 1);
    const size_t at = end == std::string::npos ? std::string::npos
                                               : text.find(reason.substr(quote + 1, end - quote - 1));
    if (at == std::string::npos) throw InputError(name, "not valid JSON: " + reason);
    const int64_t line = 1 + std::count(text.begin(), text.begin() + static_cast<long>(at), '\n');
    throw InputError(InputLocation{name, line, -1}, "not valid JSON: " + reason);
  }
  if (!doc.is_object() || !doc.contains("keyframes") || !doc["keyframes"].is_array()) {
    throw InputError(name, "expected an object with a \"keyframes\" array");
  }
  const glm::dvec3 up = doc.contains("up") ? Vec3(doc["up"], name, "\"up\"") : default_up;
  std::vector<Keyframe> keys;
  const nlohmann::json& list = doc["keyframes"];
  for (size_t i = 0; i < list.size(); ++i) {
    const nlohmann::json& item = list[i];
    const std::string where = "keyframe " + std::to_string(i);
    if (!item.is_object() || !item.contains("position")) {
      throw InputError(name, where + " needs a \"position\"");
    }
    Keyframe key;
    key.center = Vec3(item["position"], name, where + " \"position\"");
    key.time = item.contains("time") && item["time"].is_number() ? item["time"].get<double>()
                                                                  : static_cast<double>(i);
    key.vertical_fov_deg = item.contains("fov") && item["fov"].is_number() ? item["fov"].get<double>()
                                                                           : default_fov;
    if (!(key.vertical_fov_deg > 0.0 && key.vertical_fov_deg < 180.0)) {
      throw InputError(name, where + " \"fov\" must be between 0 and 180 degrees");
    }
    if (item.contains("quaternion")) {
      const nlohmann::json& q = item["quaternion"];
      if (!q.is_array() || q.size() != 4 || !q[0].is_number() || !q[1].is_number() ||
          !q[2].is_number() || !q[3].is_number()) {
        throw InputError(name, where + " \"quaternion\" must be [qw, qx, qy, qz]");
      }
      glm::dquat cam_from_world(q[0].get<double>(), q[1].get<double>(), q[2].get<double>(),
                                q[3].get<double>());
      const double norm = glm::length(cam_from_world);
      if (!(norm > 1e-6) || !std::isfinite(norm)) {
        throw InputError(name, where + " \"quaternion\" is zero or not finite");
      }
      key.world_from_cam = glm::conjugate(cam_from_world / norm);
    } else if (item.contains("look_at")) {
      const glm::dvec3 target = Vec3(item["look_at"], name, where + " \"look_at\"");
      const glm::dvec3 view = target - key.center;
      if (glm::length(view) <= 0.0 || glm::length(glm::cross(glm::normalize(view), up)) < 1e-6) {
        throw InputError(name, where + " \"look_at\" coincides with the position or lies along \"up\"");
      }
      key.world_from_cam = LookAt(key.center, target, up).Inverse().rotation;
    } else {
      throw InputError(name, where + " needs \"look_at\" or \"quaternion\"");
    }
    if (!keys.empty() && !(key.time > keys.back().time)) {
      throw InputError(name, where + " \"time\" must be greater than the previous keyframe's");
    }
    keys.push_back(key);
  }
  if (keys.size() < 2) throw InputError(name, "a path needs at least 2 keyframes");
  return std::make_unique<KeyframePath>(std::move(keys));
}

std::unique_ptr<KeyframePath> ReadKeyframesJson(const std::filesystem::path& path,
                                                const glm::dvec3& default_up, double default_fov) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), "cannot open camera path file");
  return ReadKeyframesJson(in, path.string(), default_up, default_fov);
}

}  // namespace vdtm
