// The one percentile of Lamina's benchmarks and latency reports (docs/BENCHMARKS.md): the
// nearest rank. Of n values sorted ascending, the q-th percentile is the value at 1-based rank
// ceil(q * n), at least 1: always a value that was measured, q = 0 is the minimum and q = 1
// the maximum, so a p99 of fewer than 100 samples is the maximum (never an interpolation).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

namespace lamina::core {

// NaN for no values; q is clamped to [0, 1].
template <class T>
double percentile(std::vector<T> values, double q) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  q = std::clamp(q, 0.0, 1.0);
  const auto n = values.size();
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(n)));
  const std::size_t index = rank == 0 ? 0 : std::min(rank, n) - 1;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(index),
                   values.end());
  return static_cast<double>(values[index]);
}

}  // namespace lamina::core
