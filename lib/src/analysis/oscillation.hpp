// An oscillation sampled in time, period by period (private to lib/src/analysis): what the
// cycle simulation measures of its loop and --hunt measures of a log.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

namespace loopsmith::analysis::detail {

struct Oscillation {
  double half_range = 0.0;          ///< half the peak-to-peak of the whole series
  std::vector<double> ups;          ///< upward crossings of its mid-range, in samples (interpolated)
  std::vector<double> amplitudes;   ///< each whole period's half peak-to-peak
  double first_third = 0.0, last_third = 0.0;  ///< the mean amplitude of the first and last third of the periods
  /// The mean period in samples (0 with fewer than two crossings).
  double period_samples() const {
    return ups.size() < 2 ? 0.0 : (ups.back() - ups.front()) / static_cast<double>(ups.size() - 1);
  }
};

inline Oscillation oscillation_of(const std::vector<double>& v) {
  Oscillation o;
  if (v.empty()) return o;
  const auto [vmin, vmax] = std::minmax_element(v.begin(), v.end());
  o.half_range = 0.5 * (*vmax - *vmin);
  const double mid = 0.5 * (*vmax + *vmin);
  for (std::size_t k = 1; k < v.size(); ++k)
    if (v[k - 1] < mid && v[k] >= mid) o.ups.push_back(static_cast<double>(k - 1) + (mid - v[k - 1]) / (v[k] - v[k - 1]));
  for (std::size_t i = 1; i < o.ups.size(); ++i) {
    const auto from = v.begin() + static_cast<long>(std::ceil(o.ups[i - 1]));
    const auto to = v.begin() + static_cast<long>(std::ceil(o.ups[i])) + 1;
    const auto [lo, hi] = std::minmax_element(from, std::min(to, v.end()));
    o.amplitudes.push_back(0.5 * (*hi - *lo));
  }
  if (!o.amplitudes.empty()) {
    const std::size_t k = std::max<std::size_t>(1, o.amplitudes.size() / 3);
    for (std::size_t i = 0; i < k; ++i) {
      o.first_third += o.amplitudes[i];
      o.last_third += o.amplitudes[o.amplitudes.size() - 1 - i];
    }
    o.first_third /= static_cast<double>(k);
    o.last_third /= static_cast<double>(k);
  }
  return o;
}

}  // namespace loopsmith::analysis::detail
