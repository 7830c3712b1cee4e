// Helpers shared by the tests.
#pragma once

#include <cmath>
#include <random>
#include <string>

namespace loopsmith::test {

inline std::string data_path(const std::string& rel) { return std::string(LOOPSMITH_DATA_DIR) + "/" + rel; }

/// |a - b| <= rel * max(|a|, |b|) (and abs for values near 0).
inline bool close(double a, double b, double rel, double abs = 0.0) {
  return std::abs(a - b) <= std::max(rel * std::max(std::abs(a), std::abs(b)), abs);
}

}  // namespace loopsmith::test

#include <complex>

namespace loopsmith::test {

/// ZOH of K / (s (a s^2 + b s + 1)) at z, worked by hand from partial fractions of P(s)/s:
///   P(s)/s = c2/s^2 + c1/s + sum_i r_i/(s - p_i), c2 = K, c1 = -K b,
///   r_i = K / (p_i^2 a (p_i - p_j)),
/// and (1 - 1/z) Z{.}: c2/s^2 -> c2 T/(z - 1), c1/s -> c1, r/(s - p) -> r (z - 1)/(z - e^{pT}).
/// Independent of the library's state-space / w-plane route.
inline std::complex<double> zoh_third_order_by_hand(double K, double a, double b, double T, std::complex<double> z) {
  using C = std::complex<double>;
  const C disc = std::sqrt(C(b * b - 4.0 * a, 0.0));
  const C p1 = (-b + disc) / (2.0 * a);
  const C p2 = (-b - disc) / (2.0 * a);
  const C r1 = K / (p1 * p1 * a * (p1 - p2));
  const C r2 = K / (p2 * p2 * a * (p2 - p1));
  return K * T / (z - 1.0) - K * b + r1 * (z - 1.0) / (z - std::exp(p1 * T)) +
         r2 * (z - 1.0) / (z - std::exp(p2 * T));
}

}  // namespace loopsmith::test
