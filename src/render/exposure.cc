#include "render/exposure.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <numeric>
#include <optional>
#include <sstream>
#include <utility>

#include <tbb/parallel_for.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/statistics.h"
#include "core/stopwatch.h"
#include "render/compositor.h"

namespace vdtm {
namespace {

// The finest colour level of `view` whose longer side is at most `size`.
int CoarseLevel(const SourceView& view, int size) {
  for (int l = 0; l < view.color_levels(); ++l) {
    if (std::max(view.color[l].width, view.color[l].height) <= size) return l;
  }
  return view.color_levels() - 1;
}

// Colour of `view` at prepared-image pixel (u, v) from level `level`, straight (not
// premultiplied), and its feather.
glm::vec4 CoarseColour(const SourceView& view, int level, float u, float v) {
  const float s = 1.0f / static_cast<float>(1 << level);
  const glm::vec4 t = SampleLevel(view.color[level], u * s, v * s);
  if (!(t.w > 0.0f)) return glm::vec4(0.0f);
  return glm::vec4(glm::vec3(t) / t.w, t.w);
}

// Enough feather and every channel above 0 (a logarithm); the range test is per pair (InRange).
bool Usable(const glm::vec4& c, const ExposureOptions& o) {
  if (c.w < o.min_feather) return false;
  for (int k = 0; k < 3; ++k) {
    if (!(c[k] > 0.0f)) return false;
  }
  return true;
}

// Is the radiance of a sample between the dark and clipping limits of both photos? Clipping in
// photo i happens at observed c_i = g_i L, so the radiance must lie in (dark / min g,
// saturated / max g); both photos' estimates of it (log c - log g) are tested against the same
// limits. Testing each photo's observed value against a fixed limit instead keeps, near the
// limit, only the samples whose noise moved the brighter photo down: its gain came out 4 %
// low on a capture varied by +-0.5 stop. The gains come from the previous pass (1 at first).
bool InRange(const glm::vec3& log_i, const glm::vec3& log_j, const glm::vec3& gain_i,
             const glm::vec3& gain_j, const ExposureOptions& o) {
  for (int k = 0; k < 3; ++k) {
    const float lo = std::log(o.dark) - std::min(gain_i[k], gain_j[k]);
    const float hi = std::log(o.saturated) - std::max(gain_i[k], gain_j[k]);
    const float ri = log_i[k] - gain_i[k], rj = log_j[k] - gain_j[k];
    if (!(ri > lo && ri < hi && rj > lo && rj < hi)) return false;
  }
  return true;
}

struct SurfaceSample {
  glm::vec3 p;
  glm::vec3 normal;
  int32_t face;
  glm::vec3 log_colour;
};

// The proxy points source i sees on a grid of its coarsest depth map, with usable colour.
std::vector<SurfaceSample> SamplesOf(const SourceView& view, int level, const ExposureOptions& o) {
  std::vector<SurfaceSample> out;
  const DepthLevel& d = view.depth.back();
  const int stride = std::max(
      1, static_cast<int>(std::ceil(std::sqrt(static_cast<double>(d.width) * d.height /
                                              std::max(1, o.samples_per_photo)))));
  const PinholeIntrinsics& k = view.camera.intrinsics;
  const glm::mat3 local_from_cam = glm::transpose(view.camera.rotation);
  const glm::vec3 c = view.camera.center;
  for (int y = stride / 2; y < d.height; y += stride) {
    for (int x = stride / 2; x < d.width; x += stride) {
      const size_t i = static_cast<size_t>(y) * d.width + x;
      const int32_t face =
          d.data16() != nullptr
              ? (d.data16()[i] == kNoFace16 ? kNoFace : static_cast<int32_t>(d.data16()[i]))
              : d.data32()[i];
      if (face == kNoFace) continue;
      // The texel's centre in the prepared image, its ray, and where it meets the face's plane.
      const float u = (x + 0.5f) * static_cast<float>(view.width()) / d.width;
      const float v = (y + 0.5f) * static_cast<float>(view.height()) / d.height;
      const glm::vec3 ray = local_from_cam * glm::vec3(static_cast<float>((u - k.cx) / k.fx),
                                                       static_cast<float>((v - k.cy) / k.fy), 1.0f);
      const glm::vec4 plane = (*view.face_planes)[face];
      const glm::vec3 n(plane);
      const float denominator = glm::dot(n, ray);
      if (std::abs(denominator) < 1e-6f) continue;
      const float t = (plane.w - glm::dot(n, c)) / denominator;
      if (!(t > 0.0f)) continue;
      const glm::vec4 colour = CoarseColour(view, level, u, v);
      if (!Usable(colour, o)) continue;
      out.push_back({c + t * ray, n, face,
                     glm::vec3(std::log(colour.r), std::log(colour.g), std::log(colour.b))});
    }
  }
  return out;
}

// Solves (A + ridge I) x = b for symmetric positive definite A (n x n, row-major), Cholesky.
std::vector<double> SolveSpd(std::vector<double> a, std::vector<double> b, int n) {
  for (int j = 0; j < n; ++j) {
    double diag = a[static_cast<size_t>(j) * n + j];
    for (int k = 0; k < j; ++k) diag -= a[static_cast<size_t>(j) * n + k] * a[static_cast<size_t>(j) * n + k];
    VDTM_CHECK_MSG(diag > 0.0, "exposure system is not positive definite");
    const double l = std::sqrt(diag);
    a[static_cast<size_t>(j) * n + j] = l;
    for (int i = j + 1; i < n; ++i) {
      double s = a[static_cast<size_t>(i) * n + j];
      const double* ri = &a[static_cast<size_t>(i) * n];
      const double* rj = &a[static_cast<size_t>(j) * n];
      for (int k = 0; k < j; ++k) s -= ri[k] * rj[k];
      a[static_cast<size_t>(i) * n + j] = s / l;
    }
  }
  for (int i = 0; i < n; ++i) {  // L y = b
    double s = b[i];
    for (int k = 0; k < i; ++k) s -= a[static_cast<size_t>(i) * n + k] * b[k];
    b[i] = s / a[static_cast<size_t>(i) * n + i];
  }
  for (int i = n - 1; i >= 0; --i) {  // L^T x = y
    double s = b[i];
    for (int k = i + 1; k < n; ++k) s -= a[static_cast<size_t>(k) * n + i] * b[k];
    b[i] = s / a[static_cast<size_t>(i) * n + i];
  }
  return b;
}

}  // namespace

bool ExposureOptions::Validate(std::string* why) const {
  if (samples_per_photo < 1 || max_partners < 1 || color_size < 1 || min_pair_samples < 1 ||
      iterations < 1 || passes < 1) {
    *why = "exposure sample counts, partners, colour size, iterations and passes must be >= 1";
    return false;
  }
  if (!(dark >= 0.0f && dark < saturated && saturated <= 1.0f && huber > 0.0f &&
        mad_floor > 0.0f && min_feather > 0.0f && min_feather <= 1.0f)) {
    *why = "exposure thresholds must satisfy 0 <= dark < saturated <= 1, huber > 0, mad_floor > 0, feather in (0, 1]";
    return false;
  }
  return true;
}

std::vector<double> SolveLogGains(int photos, const std::vector<LogRatio>& pairs,
                                  const ExposureOptions& exposure) {
  const int n = photos;
  std::vector<double> a(n, 0.0);
  if (n == 0) return a;
  double total = 0.0;
  for (const LogRatio& r : pairs) total += r.weight;
  // The ridge fixes photos without partners (and the mean of each connected component) at 0; it
  // is 1e-9 of the average weight per photo, far below any measurement.
  const double ridge = std::max(1e-12, 1e-9 * total / n);
  for (int iteration = 0; iteration < exposure.iterations; ++iteration) {
    std::vector<double> m(static_cast<size_t>(n) * n, 0.0), b(n, 0.0);
    for (int i = 0; i < n; ++i) m[static_cast<size_t>(i) * n + i] = ridge;
    for (const LogRatio& r : pairs) {
      const double e = r.ratio - (a[r.i] - a[r.j]);
      // Huber: quadratic within the scale, linear beyond (weight scale / |e|).
      const double w = r.weight * std::min(1.0, exposure.huber / std::max(std::abs(e), 1e-12));
      m[static_cast<size_t>(r.i) * n + r.i] += w;
      m[static_cast<size_t>(r.j) * n + r.j] += w;
      m[static_cast<size_t>(r.i) * n + r.j] -= w;
      m[static_cast<size_t>(r.j) * n + r.i] -= w;
      b[r.i] += w * r.ratio;
      b[r.j] -= w * r.ratio;
    }
    std::vector<double> next = SolveSpd(std::move(m), std::move(b), n);
    double change = 0.0;
    for (int i = 0; i < n; ++i) change = std::max(change, std::abs(next[i] - a[i]));
    a = std::move(next);
    if (change < 1e-7) break;
  }
  const double mean = std::accumulate(a.begin(), a.end(), 0.0) / n;
  for (double& x : a) x -= mean;
  return a;
}

namespace {

// The photos' coarse colour levels (longer side at most color_size), coarser by `*extra_out`
// only where a single photo's would not fit the budget.
std::vector<int> CoarseLevels(const SourceStore& store, const ExposureOptions& exposure,
                              int* extra_out) {
  const int n = static_cast<int>(store.size());
  int extra = 0;
  std::vector<int> levels(n);
  for (;; ++extra) {
    size_t largest = 0;
    bool coarsest = true;
    for (int j = 0; j < n; ++j) {
      const SourceView& v = store.view(j);
      levels[j] = std::min(CoarseLevel(v, exposure.color_size) + extra, v.color_levels() - 1);
      coarsest &= levels[j] == v.color_levels() - 1;
      largest = std::max(largest, v.BytesFrom(levels[j]) - v.BytesFrom(v.color_levels()));
    }
    if (largest <= store.SourceBytesAvailable() || coarsest) break;
  }
  *extra_out = extra;
  return levels;
}

// The sources in consecutive groups whose coarse levels fit the budget together: one group when
// all fit (no budget, or a roomy one). The estimate reads one group's levels at a time, so its
// result does not depend on the grouping, hence on the budget.
std::vector<std::vector<int>> GroupsWithinBudget(const SourceStore& store, const std::vector<int>& levels) {
  const size_t available = store.SourceBytesAvailable();
  std::vector<std::vector<int>> groups(1);
  size_t bytes = 0;
  for (int j = 0; j < static_cast<int>(levels.size()); ++j) {
    const SourceView& v = store.view(j);
    const size_t b = v.BytesFrom(levels[j]) - v.BytesFrom(v.color_levels());
    if (!groups.back().empty() && bytes + b > available) {
      groups.emplace_back();
      bytes = 0;
    }
    groups.back().push_back(j);
    bytes += b;
  }
  return groups;
}

// The group's coarse levels resident (pinned) while the lease lives.
SourceStore::Lease AcquireGroup(SourceStore& store, const std::vector<int>& group,
                                const std::vector<int>& levels) {
  std::vector<std::pair<int32_t, int>> requests;
  for (int j : group) requests.push_back({j, levels[j]});
  return store.Acquire(requests);
}

// The photos that may see source i's (non-empty) samples, most nearly parallel to it first, at
// most max_partners.
std::vector<int> PartnersOf(int i, const std::vector<SurfaceSample>& samples,
                            const std::vector<Candidate>& coarse,
                            const std::vector<Frustum>& frusta, const ExposureOptions& exposure) {
  const int n = static_cast<int>(coarse.size());
  glm::vec3 lo(std::numeric_limits<float>::infinity()), hi(-lo);
  for (const SurfaceSample& s : samples) {
    lo = glm::min(lo, s.p);
    hi = glm::max(hi, s.p);
  }
  const glm::vec3 axis_i = glm::normalize(glm::vec3(coarse[i].rows[2]));
  std::vector<std::pair<float, int>> ranked;
  for (int j = 0; j < n; ++j) {
    if (j == i || !BoxMayBeInside(frusta[j], lo, hi)) continue;
    ranked.push_back({-glm::dot(axis_i, glm::normalize(glm::vec3(coarse[j].rows[2]))), j});
  }
  std::sort(ranked.begin(), ranked.end());
  if (static_cast<int>(ranked.size()) > exposure.max_partners) ranked.resize(exposure.max_partners);
  std::vector<int> partners;
  for (const auto& [unused, j] : ranked) partners.push_back(j);
  return partners;
}

// What every pass reads: per source its coarse candidate, colour level and samples.
struct PassInput {
  const SourceStore& store;
  const std::vector<int>& levels;
  const std::vector<Candidate>& coarse;
  const std::vector<std::vector<SurfaceSample>>& samples;
  const ExposureOptions& exposure;
};

struct PairRatio {
  int j;
  glm::vec3 ratio;
  glm::vec3 weight;  // per channel: samples / MAD^2
};

// Source i's samples as photo j sees them: their log ratios (in r, scratch), the count compared
// added to *compared, and the pair's measurement when enough of them compare.
std::optional<PairRatio> MeasurePair(const PassInput& in, int i, int j,
                                     const std::vector<glm::vec3>& log_gain,
                                     std::vector<float> (&r)[3], size_t* compared) {
  const ExposureOptions& exposure = in.exposure;
  const Candidate& c = in.coarse[j];
  for (std::vector<float>& channel : r) channel.clear();
  for (const SurfaceSample& s : in.samples[i]) {
    const glm::vec4 ph(s.p, 1.0f);
    const float hz = glm::dot(c.rows[2], ph);
    if (!(hz > 0.0f)) continue;
    const float u = glm::dot(c.rows[0], ph) / hz, v = glm::dot(c.rows[1], ph) / hz;
    if (!(u >= 0.0f && v >= 0.0f && u <= c.width && v <= c.height)) continue;
    const glm::vec3 d = s.p - c.center;
    const float nd = glm::dot(s.normal, d);
    if (!(nd * glm::dot(s.normal, s.p - in.coarse[i].center) > 0.0f)) continue;  // same side
    const float tan_incidence = std::min(
        kMaxTanIncidence, std::sqrt(std::max(0.0f, glm::dot(d, d) - nd * nd)) / std::abs(nd));
    if (!VisibleIn(c, s.p, u, v, hz, s.face, tan_incidence)) continue;
    const glm::vec4 colour = CoarseColour(in.store.view(j), in.levels[j], u, v);
    if (!Usable(colour, exposure)) continue;
    const glm::vec3 log_j(std::log(colour.r), std::log(colour.g), std::log(colour.b));
    if (!InRange(s.log_colour, log_j, log_gain[i], log_gain[j], exposure)) continue;
    for (int k = 0; k < 3; ++k) r[k].push_back(s.log_colour[k] - log_j[k]);
  }
  const int count = static_cast<int>(r[0].size());
  *compared += count;
  if (count < exposure.min_pair_samples) return std::nullopt;
  // The pair's measurement, and its precision: the median's variance is about
  // (1.4826 MAD)^2 pi / (2 n) for n samples, so a pair whose ratios spread (the proxy
  // misregistered there, the views far apart) counts less than a tight one of as many.
  glm::vec3 median, weight;
  for (int k = 0; k < 3; ++k) {
    median[k] = UpperMedianInPlace(r[k].begin(), r[k].end());
    for (float& x : r[k]) x = std::abs(x - median[k]);
    const float mad = std::max(UpperMedianInPlace(r[k].begin(), r[k].end()), exposure.mad_floor);
    weight[k] = static_cast<float>(count) / (mad * mad);
  }
  return PairRatio{j, median, weight};
}

// The log gains of a pass's pair measurements, per channel; the pass's counts in *estimate.
void SolvePass(const std::vector<std::vector<PairRatio>>& found,
               const std::vector<size_t>& compared, const ExposureOptions& exposure,
               std::vector<glm::vec3>* log_gain, ExposureEstimate* estimate) {
  const int n = static_cast<int>(found.size());
  std::vector<LogRatio> channel[3];
  estimate->pairs = estimate->samples = 0;
  for (int i = 0; i < n; ++i) {
    for (const PairRatio& pr : found[i]) {
      for (int k = 0; k < 3; ++k) {
        channel[k].push_back({i, pr.j, static_cast<double>(pr.ratio[k]), static_cast<double>(pr.weight[k])});
      }
    }
    estimate->pairs += found[i].size();
    estimate->samples += compared[i];
  }
  for (int k = 0; k < 3; ++k) {
    const std::vector<double> a = SolveLogGains(n, channel[k], exposure);
    for (int i = 0; i < n; ++i) (*log_gain)[i][k] = static_cast<float>(a[i]);
  }
}

}  // namespace

ExposureEstimate EstimateExposure(SourceStore& store, const RenderOptions& options,
                                  const ExposureOptions& exposure) {
  std::string why;
  VDTM_CHECK_MSG(exposure.Validate(&why), why);
  const Stopwatch stopwatch;
  const int n = static_cast<int>(store.size());
  ExposureEstimate estimate;
  estimate.gains.assign(n, glm::vec3(1.0f));
  if (n < 2) return estimate;

  const std::vector<int> levels = CoarseLevels(store, exposure, &estimate.coarser_levels);
  const std::vector<std::vector<int>> groups = GroupsWithinBudget(store, levels);
  estimate.groups = groups.size();

  std::vector<Candidate> coarse;
  for (int j = 0; j < n; ++j) coarse.push_back(MakeCoarseCandidate(store.view(j), j, options));
  std::vector<Frustum> frusta;
  for (const Candidate& c : coarse) frusta.push_back(FrustumOf(c));

  // Per source: its samples and partners, found once, a group at a time.
  std::vector<std::vector<SurfaceSample>> samples(n);
  std::vector<std::vector<int>> partners(n);
  for (const std::vector<int>& group : groups) {
    const SourceStore::Lease lease = AcquireGroup(store, group, levels);
    tbb::parallel_for(size_t{0}, group.size(), [&](size_t g) {
      const int i = group[g];
      samples[i] = SamplesOf(store.view(i), levels[i], exposure);
      if (!samples[i].empty()) partners[i] = PartnersOf(i, samples[i], coarse, frusta, exposure);
    });
  }
  // Which group holds each source.
  std::vector<size_t> group_of(n, 0);
  for (size_t g = 0; g < groups.size(); ++g) {
    for (int j : groups[g]) group_of[j] = g;
  }

  // Passes: pair medians with the range test at the previous pass's gains, then the solve. A
  // pair is measured while its partner's group is resident; the pairs are kept in partner
  // order, so the solve sums them in the same order whatever the grouping.
  const PassInput in{store, levels, coarse, samples, exposure};
  std::vector<glm::vec3> log_gain(n, glm::vec3(0.0f));
  for (int pass = 0; pass < exposure.passes; ++pass) {
    std::vector<std::vector<std::optional<PairRatio>>> measured(n);
    for (int i = 0; i < n; ++i) measured[i].resize(partners[i].size());
    std::vector<size_t> compared(n, 0);
    for (size_t g = 0; g < groups.size(); ++g) {
      const SourceStore::Lease lease = AcquireGroup(store, groups[g], levels);
      tbb::parallel_for(0, n, [&](int i) {
        std::vector<float> r[3];
        for (size_t p = 0; p < partners[i].size(); ++p) {
          const int j = partners[i][p];
          if (group_of[j] == g) measured[i][p] = MeasurePair(in, i, j, log_gain, r, &compared[i]);
        }
      });
    }
    std::vector<std::vector<PairRatio>> found(n);
    for (int i = 0; i < n; ++i) {
      for (const std::optional<PairRatio>& pair : measured[i]) {
        if (pair) found[i].push_back(*pair);
      }
    }
    SolvePass(found, compared, exposure, &log_gain, &estimate);
  }
  for (int i = 0; i < n; ++i) estimate.gains[i] = glm::exp(log_gain[i]);
  estimate.seconds = stopwatch.Seconds();
  return estimate;
}

SourceKey ExposureKey(const std::vector<SourceKey>& source_keys, const RenderOptions& options,
                      const ExposureOptions& exposure) {
  SourceKeyHasher hasher;
  hasher.AddString("exposure 2");  // 2: pairs weighted by their spread (mad_floor)
  for (const SourceKey& k : source_keys) hasher.AddValue(k);
  hasher.AddValue(options.depth_bias_pixels);
  hasher.AddValue(exposure.samples_per_photo);
  hasher.AddValue(exposure.max_partners);
  hasher.AddValue(exposure.color_size);
  hasher.AddValue(exposure.min_feather);
  hasher.AddValue(exposure.dark);
  hasher.AddValue(exposure.saturated);
  hasher.AddValue(exposure.min_pair_samples);
  hasher.AddValue(exposure.huber);
  hasher.AddValue(exposure.mad_floor);
  hasher.AddValue(exposure.iterations);
  hasher.AddValue(exposure.passes);
  return hasher.Finish();
}

std::filesystem::path ExposureCachePath(const std::filesystem::path& dir, const SourceKey& key) {
  return dir / (key.Hex() + ".exposure.txt");
}

bool ReadExposureFile(const std::filesystem::path& path, const SourceKey& key,
                      const std::vector<std::string>& names, std::vector<glm::vec3>* gains,
                      std::string* why) {
  std::ifstream in(path);
  if (!in) {
    *why = "no exposure file " + path.string();
    return false;
  }
  in.imbue(std::locale::classic());
  std::string magic, kind, hex;
  int version = 0;
  size_t count = 0;
  if (!(in >> magic >> kind >> version >> hex >> count) || magic != "vdtm" || kind != "exposure" ||
      version != 1 || hex != key.Hex() || count != names.size()) {
    *why = path.string() + ": another version, key or source count";
    return false;
  }
  std::vector<glm::vec3> read(count);
  std::string line;
  std::getline(in, line);  // the rest of the header line
  for (size_t i = 0; i < count; ++i) {
    // "NAME R G B": the name may hold spaces, the last three fields are the gains.
    bool ok = static_cast<bool>(std::getline(in, line));
    ok = ok && line.size() > names[i].size() && line.compare(0, names[i].size(), names[i]) == 0;
    if (ok) {
      std::istringstream fields(line.substr(names[i].size()));
      fields.imbue(std::locale::classic());
      ok = static_cast<bool>(fields >> read[i].r >> read[i].g >> read[i].b) &&
           read[i].r > 0.0f && read[i].g > 0.0f && read[i].b > 0.0f;
    }
    if (!ok) {
      *why = path.string() + ": entry " + std::to_string(i + 1) + " is not " + names[i] + " R G B";
      return false;
    }
  }
  *gains = std::move(read);
  return true;
}

void WriteExposureFile(const std::filesystem::path& path, const SourceKey& key,
                       const std::vector<std::string>& names, const std::vector<glm::vec3>& gains) {
  VDTM_CHECK(names.size() == gains.size());
  WriteFileAtomically(path, [&](std::ostream& out) {
    out.imbue(std::locale::classic());
    out << "vdtm exposure 1 " << key.Hex() << ' ' << names.size() << '\n';
    char line[64];
    for (size_t i = 0; i < names.size(); ++i) {
      std::snprintf(line, sizeof(line), " %.9g %.9g %.9g\n", gains[i].r, gains[i].g, gains[i].b);
      out << names[i] << line;
    }
  });
}

}  // namespace vdtm
