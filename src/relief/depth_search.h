// Model-based stereo for one key photo (thesis ch. 7, Debevec 1996): each neighbour is warped
// onto the key photo through the proxy, so that what remains to be found is only the relief the
// proxy lacks, a small offset of the proxy's depth along each key ray.
//
// The unknown per key pixel is s = ln(z / z_proxy), the log of the depth relative to the proxy's:
// scale-free, and a band |s| <= B is the same band for a near and a far surface. For every
// hypothesis s, each neighbour's grey image is sampled where the key ray's point at depth
// z_proxy e^s projects, and compared with the key image by normalised cross-correlation over a
// window (invariant to each photo's exposure and white balance). Neighbours that cannot see the
// point (outside their frame, masked there, or behind the proxy in their depth map) give no
// cost; of the others, the mean of the best `best_of` costs is the pixel's cost ("Handling
// occlusions in dense multi-view stereo", Kang, Szeliski, Chai 2001: an occluded neighbour is
// one of the worse ones). A cost towards the proxy, `prior` |s| / B, and semi-global smoothing
// ("Stereo processing by semiglobal matching and mutual information", Hirschmüller 2008; four
// paths, penalties `smooth_small` for one hypothesis step and `smooth_large` for more) keep the
// proxy where the photos say nothing: an untextured wall has a flat cost, and the prior wins.
//
// Coarse to fine: the coarsest level searches the whole band in `coarse_hypotheses` steps; each
// finer level searches `fine_hypotheses` steps within two coarse steps of the coarser answer.
// A pixel's answer is kept only when it is confident: the key window is textured (grey standard
// deviation at least `texture_floor`), the best correlation reaches `min_ncc` and beats every
// hypothesis more than two steps away by `min_margin`, and the answer is not at the end of the
// range searched (truth outside it: a mirror's virtual image lies far behind
// the glass).
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "relief/stereo_view.h"

namespace vdtm {

struct DepthSearchOptions {
  int window = 7;              // NCC window side, pixels of each level (odd)
  int best_of = 2;             // neighbours averaged per pixel, the best ones
  int coarse_hypotheses = 33;  // depth steps across the whole band at the coarsest level
  int fine_hypotheses = 9;     // steps at each finer level, within two coarse steps
  double min_ncc = 0.5;
  double min_margin = 0.1;  // NCC by which the best beats every hypothesis 3+ steps away
  double texture_floor = 0.005;  // grey standard deviation of a textured window, [0, 1] units
  double prior = 0.1;            // cost of the band's edge relative to the proxy (NCC units)
  double smooth_small = 0.03;    // SGM P1, NCC units
  double smooth_large = 0.25;    // SGM P2, NCC units

  bool Validate(std::string* why) const;
};

// A key photo's answer at its finest level: s = ln(z / z_proxy) per pixel, NaN where the search
// was not confident or the proxy shows nothing; `step` the spacing of the finest hypotheses.
struct ReliefDepthMap {
  cv::Mat offset;  // CV_32F, the size of the key view's finest level
  double step = 0.0;
  size_t confident = 0;  // pixels with an answer
  size_t searched = 0;   // pixels on the proxy, inside the frame and not masked
};

// Searches `key` against `neighbours` (the same levels) within |s| <= band.
ReliefDepthMap SearchReliefDepth(const StereoView& key, const std::vector<const StereoView*>& neighbours,
                                 double band, const DepthSearchOptions& options);

}  // namespace vdtm
