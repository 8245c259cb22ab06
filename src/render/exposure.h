// Exposure compensation (issue 14, item 5): photos of one capture differ in exposure and white
// balance (auto exposure, clouds, the camera's white balance), and a blend whose weights peak at
// each source camera turns those differences into seams and, along a path through the photos, a
// brightness pulse. Each photo gets a gain per channel, estimated from what overlapping photos
// see of the proxy, and every sample of it is divided by that gain when blended.
//
// Model: photo i records g_ic * L_c(p) in linear light for the surface point p, channel c (a
// diagonal, von Kries transform: what a camera's exposure time, aperture, ISO and white balance
// apply). So log c_i(p) - log c_j(p) = a_ic - a_jc with a = log g, one linear equation per point
// that two photos see, independent of the unknown radiance.
//
// Why no more than a gain per channel. An offset (black level, flare) or a change of tone curve
// needs each pair's samples to span the intensity range, and their ratios at the dark end are
// dominated by 8-bit quantisation and by the proxy's misregistration; a 3x3 colour matrix needs
// saturated colours in every overlap; vignetting needs the image position, which a rough proxy's
// misregistration near the borders confounds. The synthetic captures and sample_project vary only
// exposure and white balance, which the diagonal model represents exactly; a gain cannot
// represent an ex-camera JPEG's tone curve differing from sRGB between photos: that stays.
//
// Estimator:
//   samples    per photo i, a grid of at most `samples_per_photo` texels of its coarsest depth
//              map (always resident: kPreselectDepthSize): the proxy point p seen there;
//   partners   photos whose frustum meets the box of i's samples, at most `max_partners` of
//              them, those whose optical axis is closest to i's first (similar directions see
//              the same radiance on non-Lambertian surfaces);
//   pairs      p in j's frame, on the side j sees, visible in j's coarsest depth map (VisibleIn);
//              colour from both photos at a coarse level (at most `color_size` pixels a side);
//              samples whose feather is below `min_feather` in either are skipped, and those
//              whose radiance, as both photos estimate it with the previous pass's gains, is
//              not above `dark` / min gain and below `saturated` / max gain in every channel
//              (dark or clipped in one of them: the same limits for both, so the selection does
//              not bias the ratio; `passes` passes, the first with gains 1); the pair's per-channel
//              median of log c_i - log c_j is its measurement (robust to occluders, shadows and
//              highlights that one photo sees, up to half of the samples), and its weight
//              n_ij = samples / MAD^2 (MAD at least `mad_floor`), the inverse of the median's
//              variance up to a constant: where the proxy is misregistered or the views far
//              apart, the ratios spread and the pair counts less (on a synthetic capture with
//              relief the proxy lacks, the worst gain error fell from 2.4 % with n_ij = samples
//              to 1.3 %; 0.8 % with the true mesh as the proxy);
//   solve      per channel, minimise sum_ij n_ij rho(m_ij - (a_i - a_j)) by iteratively
//              reweighted least squares with Huber's loss (scale `huber` in log units): an N x N
//              symmetric positive definite system (the graph Laplacian plus a tiny ridge that
//              fixes photos without partners at 0), Cholesky, then the mean of a is subtracted:
//              the geometric mean of each channel's gains is 1, so the render keeps the capture's
//              mean exposure and white balance (the absolute exposure is not observable).
// Cost: O(N * samples_per_photo * max_partners) projections and an O(N^3) solve per iteration
// (500 photos: about 40 M flops each); memory: the coarse colour levels of every photo at once
// (a few hundred kB each) and one record per pair.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "render/render_options.h"
#include "render/source_cache.h"
#include "render/source_store.h"

namespace vdtm {

struct ExposureOptions {
  int samples_per_photo = 1024;
  int max_partners = 24;
  int color_size = 256;        // the coarse colour level sampled: longer side at most this
  float mad_floor = 0.004f;  // log units: below the 8-bit quantisation of mid-tones
  float min_feather = 0.75f;   // of both samples (premultiplied coverage at the coarse level)
  float dark = 0.02f;          // linear; every channel above it
  float saturated = 0.85f;     // linear (sRGB code ~237); every channel below it
  int min_pair_samples = 16;   // a pair with fewer is not measured
  float huber = 0.03f;         // log units (3 %)
  int iterations = 12;         // of IRLS, per pass
  int passes = 3;              // the range test at the previous pass's gains (InRange)

  bool Validate(std::string* why) const;
};

struct ExposureEstimate {
  // Per source, in source order: the photo's estimated gain per channel (linear RGB), geometric
  // mean 1 over the sources. A sample is divided by it when blended.
  std::vector<glm::vec3> gains;
  size_t pairs = 0;    // photo pairs measured
  size_t samples = 0;  // sample pairs compared
  double seconds = 0.0;
  bool from_cache = false;
  // Levels coarser than ExposureOptions::color_size the photos were sampled at because one
  // photo's coarse level alone did not fit the memory budget (0: the budget played no part;
  // else the gains differ slightly from those of a larger budget). Photos whose coarse levels
  // do not fit together are read a group at a time, with the same result.
  int coarser_levels = 0;
  size_t groups = 1;  // how many groups the photos were read in
};

// Estimates the gains of every source of `store` (visibility with `options`' depth bias). Makes
// the coarse colour levels resident (Acquire) for the estimate and releases them after.
ExposureEstimate EstimateExposure(SourceStore& store, const RenderOptions& options,
                                  const ExposureOptions& exposure = {});

// The solve alone, for one channel: `pairs` of (i, j, m_ij = a_i - a_j measured, weight n_ij);
// returns a (log gains) with mean 0 over `photos`.
struct LogRatio {
  int i = 0, j = 0;
  double ratio = 0.0;
  double weight = 1.0;
};
std::vector<double> SolveLogGains(int photos, const std::vector<LogRatio>& pairs,
                                  const ExposureOptions& exposure = {});

// The key of the estimate of a set of sources: every source's key, in order, and the options.
SourceKey ExposureKey(const std::vector<SourceKey>& source_keys, const RenderOptions& options,
                      const ExposureOptions& exposure = {});
// "<dir>/<key>.exposure.txt".
std::filesystem::path ExposureCachePath(const std::filesystem::path& dir, const SourceKey& key);
// Text: "vdtm exposure 1 <key hex> <count>", then per source "NAME R G B". False (and why) for a
// missing file, another key, or names that disagree with `names`.
bool ReadExposureFile(const std::filesystem::path& path, const SourceKey& key,
                      const std::vector<std::string>& names, std::vector<glm::vec3>* gains,
                      std::string* why);
// Atomically (temporary file and rename); throws InputError naming the file when it fails.
void WriteExposureFile(const std::filesystem::path& path, const SourceKey& key,
                       const std::vector<std::string>& names, const std::vector<glm::vec3>& gains);

}  // namespace vdtm
