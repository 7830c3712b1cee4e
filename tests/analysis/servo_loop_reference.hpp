// A joint hunting under a gain file's servo, written out for tests (the reference the cycle
// simulation and the friction-from-cycle solve are checked against): the runtime's own ServoComp
// and DAC rounding (runtime::dac_output), the plant in 64 exact ZOH substeps a sample and the
// stick-slip element moved at each (no path model), started `start_rad` off rest. Optionally the
// servo holds `reference_rad` and reads the joint through a resolver of `count_rad` (its counts
// at whole multiples of it from 0, as runtime and rig read them): the loop in the joint's own
// coordinates, not shifted to its rest; and with Gaussian noise of `noise_rad` on what it
// measures (before the resolver, drawn from a generator of the test's own seed).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "loopsmith/lti/discretize.hpp"
#include "loopsmith/model/nonlinearity.hpp"
#include "loopsmith/runtime/hardware.hpp"
#include "loopsmith/runtime/servo_comp.hpp"

namespace loopsmith::test {

/// The joint position a sample for `seconds` (as the resolver reads it, where there is one).
inline std::vector<double> hunting_joint(const lti::TransferFunction& plant, const model::Nonlinearity& element,
                                         const runtime::ServoCompConfig& cfg, int dac_bits, double fs, double seconds,
                                         double start_rad, double reference_rad = 0.0, double count_rad = 0.0,
                                         double noise_rad = 0.0, std::uint64_t seed = 0) {
  constexpr int kSub = 64;
  const double T = 1.0 / fs;
  const auto d = lti::zoh_state_space(plant, T / kSub);
  Eigen::VectorXd x = d.C.transpose() * ((reference_rad + start_rad) / d.C.squaredNorm());
  model::ElementState el = element.rest(d.C.dot(x));
  runtime::ServoComp servo(cfg);
  const auto reading = [&](double y) { return count_rad > 0.0 ? count_rad * std::round(y / count_rad) : y; };
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const auto measured = [&](double y) { return reading(noise_rad > 0.0 ? y + noise_rad * gauss(rng) : y); };
  std::vector<double> ys;
  const long n = static_cast<long>(seconds * fs);
  for (long k = 0; k < n; ++k) {
    const double u = runtime::dac_output(servo.step(reference_rad, measured(el.y)).command_counts, dac_bits);
    for (int j = 0; j < kSub; ++j) {
      x = d.Phi * x + d.Gamma * u;
      el = element.step(el, d.C.dot(x));
    }
    ys.push_back(reading(el.y));
  }
  return ys;
}

}  // namespace loopsmith::test
