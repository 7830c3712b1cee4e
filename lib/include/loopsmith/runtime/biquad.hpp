// A second-order section y/u = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2), in the
// transposed direct form II, the building block of every discrete filter and compensator the
// runtime runs. Real-time code (STYLE.md): no allocation, step() is noexcept.
#pragma once

#include <array>

namespace loopsmith::runtime {

struct BiquadCoefficients {
  double b0 = 1.0, b1 = 0.0, b2 = 0.0;  ///< numerator, in powers of z^-1
  double a1 = 0.0, a2 = 0.0;            ///< denominator (a0 = 1), in powers of z^-1
};

class Biquad {
 public:
  Biquad() = default;
  explicit Biquad(const BiquadCoefficients& c) noexcept : c_(c) {}

  double step(double u) noexcept {
    const double y = c_.b0 * u + s1_;
    s1_ = c_.b1 * u - c_.a1 * y + s2_;
    s2_ = c_.b2 * u - c_.a2 * y;
    return y;
  }
  void reset() noexcept { s1_ = s2_ = 0.0; }
  /// Sets the state so that a constant input u gives the constant output y from now on
  /// (bumpless start); exact when y is the section's DC response to u.
  void set_steady_state(double u, double y) noexcept {
    s2_ = c_.b2 * u - c_.a2 * y;
    s1_ = c_.b1 * u - c_.a1 * y + s2_;
  }
  /// Sets the two states directly (the next output is b0 u + s1).
  void set_state(double s1, double s2) noexcept {
    s1_ = s1;
    s2_ = s2;
  }
  const BiquadCoefficients& coefficients() const noexcept { return c_; }
  std::array<double, 2> state() const noexcept { return {s1_, s2_}; }

 private:
  BiquadCoefficients c_;
  double s1_ = 0.0;
  double s2_ = 0.0;
};

}  // namespace loopsmith::runtime
