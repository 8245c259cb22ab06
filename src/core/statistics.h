// Order statistics of samples (medians of residuals, distances, timings).
#pragma once

#include <algorithm>
#include <iterator>
#include <vector>

namespace vdtm {

// The median: the middle value, or the mean of the two middle ones for an even count; 0 for none.
double Median(std::vector<double> values);

// The upper median: the element at index n / 2 once sorted (for an even count, the higher of the
// two middle values); reorders [begin, end), which must not be empty.
template <typename RandomIt>
typename std::iterator_traits<RandomIt>::value_type UpperMedianInPlace(RandomIt begin,
                                                                      RandomIt end) {
  const RandomIt middle = begin + (end - begin) / 2;
  std::nth_element(begin, middle, end);
  return *middle;
}

// The same of a copy; 0 for none.
template <typename T>
T UpperMedian(std::vector<T> values) {
  if (values.empty()) return T(0);
  return UpperMedianInPlace(values.begin(), values.end());
}

}  // namespace vdtm
