// Semi-global aggregation of a cost volume ("Stereo processing by semiglobal matching and mutual
// information", Hirschmüller 2008): along each of four image paths (left, right, up, down),
//   L(p, i) = C(p, i) + min(L(q, i), L(q, i +- 1) + P1, min_k L(q, k) + P2) - min_k L(q, k)
// with q the previous pixel on the path, and the four L summed. A step of one hypothesis between
// neighbouring pixels costs P1 (slanted surfaces), a jump costs P2 (depth edges). Paths restart
// at pixels that are not `active` (off the proxy, masked), so no cost leaks across them.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

namespace vdtm {

// `cost` pixel-major with `n` hypotheses per pixel of `active` (CV_8U); returns the summed
// path costs in the same layout.
std::vector<float> AggregateSemiGlobal(const std::vector<float>& cost, const cv::Mat& active, int n,
                                       float p1, float p2);

}  // namespace vdtm
