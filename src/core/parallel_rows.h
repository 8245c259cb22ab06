// Rows of an image processed in parallel (TBB), each row by one call.
#pragma once

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace vdtm {

// Calls body(y) for every y in [0, height), rows split among the threads.
template <typename F>
void ParallelRows(int height, const F& body) {
  tbb::parallel_for(tbb::blocked_range<int>(0, height), [&](const tbb::blocked_range<int>& r) {
    for (int y = r.begin(); y != r.end(); ++y) body(y);
  });
}

}  // namespace vdtm
