#include "relief/depth_search.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/imgproc.hpp>

#include "relief/sgm.h"

namespace vdtm {
namespace {

constexpr float kNan = std::numeric_limits<float>::quiet_NaN();
// Below this grey variance a window's correlation is noise: the floor keeps flat windows' NCC
// near 0 (an 8-bit code is 0.004).
constexpr float kVarianceFloor = 0.01f * 0.01f;

// The key level's rays: the proxy point of pixel i is centre + ray[i] (local frame), so the
// hypothesis s puts it at centre + e^s ray[i]. `searched` marks pixels with proxy and validity.
struct KeyRays {
  std::vector<glm::vec3> ray;
  cv::Mat searched;  // CV_8U
  cv::Mat mean, var;  // CV_32F, of the key's grey over the window
};

KeyRays MakeKeyRays(const StereoLevel& key, int window) {
  const int w = key.grey.cols, h = key.grey.rows;
  const PinholeIntrinsics& k = key.camera.intrinsics;
  KeyRays rays;
  rays.ray.assign(static_cast<size_t>(w) * h, glm::vec3(0.0f));
  rays.searched = cv::Mat::zeros(h, w, CV_8U);
  const glm::mat3 local_from_cam = glm::transpose(key.camera.rotation);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const float z = key.proxy_depth.at<float>(y, x);
      if (!std::isfinite(z) || key.valid.at<uint8_t>(y, x) == 0) continue;
      const glm::vec3 in_cam(static_cast<float>((x + 0.5 - k.cx) / k.fx) * z,
                             static_cast<float>((y + 0.5 - k.cy) / k.fy) * z, z);
      rays.ray[static_cast<size_t>(y) * w + x] = local_from_cam * in_cam;
      rays.searched.at<uint8_t>(y, x) = 1;
    }
  }
  const cv::Size box(window, window);
  cv::Mat sq;
  cv::boxFilter(key.grey, rays.mean, CV_32F, box, cv::Point(-1, -1), true, cv::BORDER_REFLECT);
  cv::boxFilter(key.grey.mul(key.grey), sq, CV_32F, box, cv::Point(-1, -1), true, cv::BORDER_REFLECT);
  rays.var = sq - rays.mean.mul(rays.mean);
  return rays;
}

float Bilinear(const cv::Mat& grey, float u, float v) {
  const float x = u - 0.5f, y = v - 0.5f;
  const int x0 = std::clamp(static_cast<int>(std::floor(x)), 0, grey.cols - 2);
  const int y0 = std::clamp(static_cast<int>(std::floor(y)), 0, grey.rows - 2);
  const float ax = std::clamp(x - x0, 0.0f, 1.0f), ay = std::clamp(y - y0, 0.0f, 1.0f);
  const float* r0 = grey.ptr<float>(y0) + x0;
  const float* r1 = grey.ptr<float>(y0 + 1) + x0;
  return (1 - ay) * ((1 - ax) * r0[0] + ax * r0[1]) + ay * ((1 - ax) * r1[0] + ax * r1[1]);
}

// The neighbour's grey where each key pixel's point at hypothesis offset `s` (per pixel) lands,
// and 1 where the neighbour sees it (in frame, not masked, not behind its proxy by more than
// the band).
void WarpNeighbour(const StereoLevel& key, const KeyRays& rays, const StereoLevel& nbr,
                   const cv::Mat& s, float occlusion_slack, cv::Mat* warped, cv::Mat* seen) {
  const int w = key.grey.cols, h = key.grey.rows;
  warped->create(h, w, CV_32F);
  seen->create(h, w, CV_32F);
  const glm::vec4* p = nbr.camera.projection_rows;
  const glm::vec4 c(key.camera.center, 1.0f);
  const glm::vec3 a(glm::dot(p[0], c), glm::dot(p[1], c), glm::dot(p[2], c));
  const float nw = static_cast<float>(nbr.grey.cols), nh = static_cast<float>(nbr.grey.rows);
  for (int y = 0; y < h; ++y) {
    float* out = warped->ptr<float>(y);
    float* ok = seen->ptr<float>(y);
    const float* sy = s.ptr<float>(y);
    const uint8_t* searched = rays.searched.ptr<uint8_t>(y);
    for (int x = 0; x < w; ++x) {
      out[x] = 0.0f;
      ok[x] = 0.0f;
      if (!searched[x]) continue;
      const glm::vec4 d(rays.ray[static_cast<size_t>(y) * w + x] * std::exp(sy[x]), 0.0f);
      const glm::vec3 q = a + glm::vec3(glm::dot(p[0], d), glm::dot(p[1], d), glm::dot(p[2], d));
      if (!(q.z > 0.0f)) continue;
      const float u = q.x / q.z, v = q.y / q.z;
      if (!(u >= 0.0f && v >= 0.0f && u < nw && v < nh)) continue;
      const int iu = static_cast<int>(u), iv = static_cast<int>(v);
      if (nbr.valid.at<uint8_t>(iv, iu) == 0) continue;
      if (q.z > nbr.proxy_depth.at<float>(iv, iu) * occlusion_slack) continue;
      out[x] = Bilinear(nbr.grey, u, v);
      ok[x] = 1.0f;
    }
  }
}

// 1 - NCC of the key and the warped neighbour over the window; NaN where part of the window is
// not seen.
void NccCost(const StereoLevel& key, const KeyRays& rays, const cv::Mat& warped, const cv::Mat& seen,
             int window, cv::Mat* cost) {
  const cv::Size box(window, window);
  const auto mean = [&](const cv::Mat& m) {
    cv::Mat out;
    cv::boxFilter(m, out, CV_32F, box, cv::Point(-1, -1), true, cv::BORDER_REFLECT);
    return out;
  };
  const cv::Mat m_seen = mean(seen), m_w = mean(warped), m_ww = mean(warped.mul(warped));
  const cv::Mat m_kw = mean(key.grey.mul(warped));
  cost->create(warped.size(), CV_32F);
  for (int y = 0; y < warped.rows; ++y) {
    for (int x = 0; x < warped.cols; ++x) {
      float& c = cost->at<float>(y, x);
      if (m_seen.at<float>(y, x) < 0.999f || seen.at<float>(y, x) == 0.0f) {
        c = kNan;
        continue;
      }
      const float mk = rays.mean.at<float>(y, x), mw = m_w.at<float>(y, x);
      const float vk = std::max(rays.var.at<float>(y, x), kVarianceFloor);
      const float vw = std::max(m_ww.at<float>(y, x) - mw * mw, kVarianceFloor);
      const float ncc = (m_kw.at<float>(y, x) - mk * mw) / std::sqrt(vk * vw);
      c = 1.0f - std::clamp(ncc, -1.0f, 1.0f);
    }
  }
}

struct LevelRange {
  cv::Mat centre;  // CV_32F per pixel
  double half = 0.0;
  int count = 0;
  double Offset(int i) const { return count > 1 ? half * (2.0 * i / (count - 1) - 1.0) : 0.0; }
  double Step() const { return count > 1 ? 2.0 * half / (count - 1) : 0.0; }
};

// The data cost volume (pixel-major, `range.count` per pixel): the mean of the best `best_of`
// neighbours' costs, 1 (no correlation) where none sees the point.
std::vector<float> DataCosts(const StereoLevel& key, const KeyRays& rays,
                             const std::vector<const StereoLevel*>& nbrs, const LevelRange& range,
                             float occlusion_slack, const DepthSearchOptions& options) {
  const int n = range.count;
  const size_t pixels = static_cast<size_t>(key.grey.cols) * key.grey.rows;
  std::vector<float> volume(pixels * n, 1.0f);
  std::vector<cv::Mat> costs(nbrs.size());
  cv::Mat s, warped, seen;
  std::vector<float> c;
  for (int i = 0; i < n; ++i) {
    s = range.centre + range.Offset(i);
    for (size_t j = 0; j < nbrs.size(); ++j) {
      WarpNeighbour(key, rays, *nbrs[j], s, occlusion_slack, &warped, &seen);
      NccCost(key, rays, warped, seen, options.window, &costs[j]);
    }
    for (size_t p = 0; p < pixels; ++p) {
      c.clear();
      for (const cv::Mat& m : costs) {
        const float v = m.ptr<float>()[p];
        if (!std::isnan(v)) c.push_back(v);
      }
      if (c.empty()) continue;
      const size_t keep = std::min(c.size(), static_cast<size_t>(options.best_of));
      std::partial_sort(c.begin(), c.begin() + keep, c.end());
      float sum = 0.0f;
      for (size_t k = 0; k < keep; ++k) sum += c[k];
      volume[p * n + i] = sum / static_cast<float>(keep);
    }
  }
  return volume;
}

// Picks each pixel's hypothesis from the aggregated costs, to a fraction of a step (parabola
// through the best and its neighbours): into `winner` wherever searched (0 elsewhere; what the
// next finer level searches around), into `confident` only where the answer is confident (NaN
// elsewhere).
void PickOffsets(const std::vector<float>& data, const std::vector<float>& total, const KeyRays& rays,
                 const LevelRange& range, double band, const DepthSearchOptions& options, cv::Mat* winner,
                 cv::Mat* confident) {
  const int n = range.count;
  const int w = rays.searched.cols, h = rays.searched.rows;
  *winner = cv::Mat::zeros(h, w, CV_32F);
  *confident = cv::Mat(h, w, CV_32F, cv::Scalar(kNan));
  const float floor_var = static_cast<float>(options.texture_floor * options.texture_floor);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t p = static_cast<size_t>(y) * w + x;
      if (!rays.searched.at<uint8_t>(y, x)) continue;
      const float* t = &total[p * n];
      const int best = static_cast<int>(std::min_element(t, t + n) - t);
      const bool inside = best > 0 && best < n - 1;
      const float denom = inside ? t[best - 1] - 2.0f * t[best] + t[best + 1] : 0.0f;
      const float frac = denom > 0.0f ? 0.5f * (t[best - 1] - t[best + 1]) / denom : 0.0f;
      const double s = range.centre.at<float>(y, x) + range.Offset(best) + frac * range.Step();
      winner->at<float>(y, x) = static_cast<float>(std::clamp(s, -band, band));
      if (!inside || rays.var.at<float>(y, x) < floor_var || std::abs(s) > band) continue;
      const float* d = &data[p * n];
      if (d[best] > 1.0 - options.min_ncc) continue;
      // Distinct: every hypothesis more than two steps away costs clearly more (noise, or a
      // surface that looks different from each photo, has many near-equal minima).
      float rival = std::numeric_limits<float>::max();
      for (int i = 0; i < n; ++i) {
        if (std::abs(i - best) > 2) rival = std::min(rival, d[i]);
      }
      if (rival - d[best] < options.min_margin) continue;
      confident->at<float>(y, x) = static_cast<float>(s);
    }
  }
}

}  // namespace

bool DepthSearchOptions::Validate(std::string* why) const {
  if (window < 3 || window % 2 == 0) return *why = "the stereo window must be odd and at least 3", false;
  if (best_of < 1) return *why = "best_of must be at least 1", false;
  if (coarse_hypotheses < 5 || fine_hypotheses < 5) return *why = "at least 5 depth steps per level", false;
  if (!(min_ncc > -1.0 && min_ncc < 1.0)) return *why = "min_ncc must lie in (-1, 1)", false;
  if (!(texture_floor >= 0.0) || !(prior >= 0.0) || !(smooth_small >= 0.0) ||
      !(smooth_large >= smooth_small)) {
    return *why = "texture floor, prior and smoothness must be >= 0, P2 >= P1", false;
  }
  return true;
}

ReliefDepthMap SearchReliefDepth(const StereoView& key, const std::vector<const StereoView*>& neighbours,
                                 double band, const DepthSearchOptions& options) {
  ReliefDepthMap result;
  cv::Mat previous, confident;
  LevelRange range;
  for (int l = static_cast<int>(key.levels.size()) - 1; l >= 0; --l) {
    const StereoLevel& level = key.levels[static_cast<size_t>(l)];
    std::vector<const StereoLevel*> nbrs;
    for (const StereoView* v : neighbours) nbrs.push_back(&v->levels[static_cast<size_t>(l)]);
    const KeyRays rays = MakeKeyRays(level, options.window);
    if (previous.empty()) {
      range.centre = cv::Mat::zeros(level.grey.size(), CV_32F);
      range.half = band;
      range.count = options.coarse_hypotheses;
    } else {
      cv::Mat filled;
      cv::medianBlur(previous, filled, 3);
      cv::resize(filled, range.centre, level.grey.size(), 0, 0, cv::INTER_LINEAR);
      range.half = 2.0 * range.Step();
      range.count = options.fine_hypotheses;
    }
    // A neighbour's proxy in front of the point by more than the band hides it.
    const float slack = static_cast<float>(std::exp(band) * 1.01);
    const std::vector<float> data = DataCosts(level, rays, nbrs, range, slack, options);
    std::vector<float> with_prior = data;
    for (size_t p = 0; p < data.size(); ++p) {
      const size_t i = p % static_cast<size_t>(range.count);
      const double s = range.centre.ptr<float>()[p / range.count] + range.Offset(static_cast<int>(i));
      with_prior[p] += static_cast<float>(options.prior * std::abs(s) / band);
    }
    const std::vector<float> total = AggregateSemiGlobal(
        with_prior, rays.searched, range.count, static_cast<float>(options.smooth_small),
        static_cast<float>(options.smooth_large));
    PickOffsets(data, total, rays, range, band, options, &previous, &confident);
    result.step = range.Step();
    result.searched = static_cast<size_t>(cv::countNonZero(rays.searched));
  }
  result.offset = confident;
  result.confident = static_cast<size_t>(cv::countNonZero(confident == confident));
  return result;
}

}  // namespace vdtm
