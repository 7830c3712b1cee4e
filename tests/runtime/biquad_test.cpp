#include "loopsmith/runtime/biquad.hpp"

#include <catch2/catch.hpp>
#include <cmath>

using loopsmith::runtime::Biquad;
using loopsmith::runtime::BiquadCoefficients;

TEST_CASE("biquad: matches its difference equation") {
  const BiquadCoefficients c{0.2, 0.3, -0.1, -0.5, 0.25};
  Biquad f(c);
  double u1 = 0, u2 = 0, y1 = 0, y2 = 0;
  for (int k = 0; k < 200; ++k) {
    const double u = std::sin(0.1 * k) + (k == 3 ? 1.0 : 0.0);
    const double y = c.b0 * u + c.b1 * u1 + c.b2 * u2 - c.a1 * y1 - c.a2 * y2;
    CHECK(f.step(u) == Approx(y).margin(1e-12));
    u2 = u1;
    u1 = u;
    y2 = y1;
    y1 = y;
  }
}

TEST_CASE("biquad: a steady state set from the DC gain holds without a bump") {
  const BiquadCoefficients c{0.2, 0.3, -0.1, -0.5, 0.25};
  const double dc = (c.b0 + c.b1 + c.b2) / (1 + c.a1 + c.a2);
  Biquad f(c);
  f.set_steady_state(2.0, 2.0 * dc);
  for (int k = 0; k < 10; ++k) CHECK(f.step(2.0) == Approx(2.0 * dc).epsilon(1e-14));
}
