// Reference trajectories for a joint: step, ramp, triangle, sine, or a table (a CSV file read
// before the loop starts). r(t) is evaluated in the loop: no allocation, noexcept.
#pragma once

#include <cmath>
#include <numbers>
#include <vector>

namespace loopsmith::runtime {

struct Trajectory {
  enum class Kind { kStep, kRamp, kTriangle, kSine, kTable };
  Kind kind = Kind::kStep;
  double amplitude_rad = 0.0;  ///< step height, triangle or sine amplitude. Unit: [rad]
  double rate_rad_s = 0.0;     ///< ramp slope. Unit: [rad/s]
  double frequency_hz = 0.0;   ///< triangle or sine. Unit: [Hz]
  double start_s = 0.0;        ///< the motion starts here. Unit: [s]
  std::vector<double> t, r;    ///< table: times [s] increasing, positions [rad]

  double at(double time) const noexcept {
    const double tt = time - start_s;
    if (tt < 0.0 && kind != Kind::kTable) return 0.0;
    switch (kind) {
      case Kind::kStep: return amplitude_rad;
      case Kind::kRamp: return rate_rad_s * tt;
      case Kind::kSine: return amplitude_rad * std::sin(2.0 * std::numbers::pi * frequency_hz * tt);
      case Kind::kTriangle: {
        // 0 at t = 0, up to +A at a quarter period, down to -A at three quarters.
        const double ph = frequency_hz * tt - std::floor(frequency_hz * tt);
        const double v = ph < 0.25 ? 4.0 * ph : (ph < 0.75 ? 2.0 - 4.0 * ph : 4.0 * ph - 4.0);
        return amplitude_rad * v;
      }
      case Kind::kTable: {
        if (t.empty()) return 0.0;
        if (time <= t.front()) return r.front();
        if (time >= t.back()) return r.back();
        std::size_t lo = 0, hi = t.size() - 1;  // binary search: no allocation
        while (hi - lo > 1) {
          const std::size_t m = (lo + hi) / 2;
          (t[m] <= time ? lo : hi) = m;
        }
        return r[lo] + (r[hi] - r[lo]) * (time - t[lo]) / (t[hi] - t[lo]);
      }
    }
    return 0.0;
  }
};

}  // namespace loopsmith::runtime
