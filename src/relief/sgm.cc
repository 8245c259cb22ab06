#include "relief/sgm.h"

#include <algorithm>
#include <limits>

#include <tbb/parallel_for.h>

namespace vdtm {
namespace {

// One path direction over lines: line `l` visits pixels start(l) + k * stride for k < length.
void AggregateLines(const std::vector<float>& cost, const uint8_t* active, int n, float p1, float p2,
                    int lines, int length, size_t line_stride, ptrdiff_t step,
                    size_t first_offset, std::vector<float>* total) {
  tbb::parallel_for(0, lines, [&](int l) {
    std::vector<float> prev(n), cur(n);
    bool have_prev = false;
    float prev_min = 0.0f;
    for (int k = 0; k < length; ++k) {
      const size_t p = first_offset + l * line_stride + static_cast<ptrdiff_t>(k) * step;
      if (!active[p]) {
        have_prev = false;
        continue;
      }
      const float* c = &cost[p * n];
      float cur_min = std::numeric_limits<float>::max();
      for (int i = 0; i < n; ++i) {
        float best = c[i];
        if (have_prev) {
          float m = std::min(prev[i], prev_min + p2);
          if (i > 0) m = std::min(m, prev[i - 1] + p1);
          if (i + 1 < n) m = std::min(m, prev[i + 1] + p1);
          best += m - prev_min;
        }
        cur[i] = best;
        cur_min = std::min(cur_min, best);
      }
      float* t = &(*total)[p * n];
      for (int i = 0; i < n; ++i) t[i] += cur[i];
      std::swap(prev, cur);
      prev_min = cur_min;
      have_prev = true;
    }
  });
}

}  // namespace

std::vector<float> AggregateSemiGlobal(const std::vector<float>& cost, const cv::Mat& active, int n,
                                       float p1, float p2) {
  const int w = active.cols, h = active.rows;
  std::vector<float> total(cost.size(), 0.0f);
  const uint8_t* a = active.ptr<uint8_t>();
  const size_t row = static_cast<size_t>(w);
  // Rows run in parallel within one direction; directions in turn, so `total` is never shared.
  AggregateLines(cost, a, n, p1, p2, h, w, row, 1, 0, &total);
  AggregateLines(cost, a, n, p1, p2, h, w, row, -1, row - 1, &total);
  AggregateLines(cost, a, n, p1, p2, w, h, 1, static_cast<ptrdiff_t>(row), 0, &total);
  AggregateLines(cost, a, n, p1, p2, w, h, 1, -static_cast<ptrdiff_t>(row), (h - 1) * row, &total);
  return total;
}

}  // namespace vdtm
