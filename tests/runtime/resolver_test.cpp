// runtime::ResolverUnwrap against the count sequence it came from: a joint's true count (any
// number of turns, either way) wrapped into 0 .. 2^bits - 1 is unwrapped back to it exactly.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>

#include "loopsmith/runtime/hardware.hpp"

using loopsmith::runtime::ResolverUnwrap;

TEST_CASE("resolver: counts wrapped at each turn are unwrapped to the true count") {
  for (int bits : {4, 12, 16, 24}) {
    INFO(bits << " bits");
    const double n = std::ldexp(1.0, bits);
    ResolverUnwrap u(bits);
    // A path of three and a half turns forward and five back, in steps just under a quarter turn.
    double truth = -0.3 * n, worst = 0.0;
    truth = std::round(truth);
    const double step = std::floor(n / 4.0) - 1.0;
    for (int k = 0; k < 200; ++k) {
      truth += (k < 14 ? step : -step);
      const double wrapped = truth - n * std::floor(truth / n);
      double angle = 0.0;
      REQUIRE(u.update(wrapped, angle) == ResolverUnwrap::Result::kOk);
      if (k == 0) truth = std::round(angle / (2.0 * std::numbers::pi / n));  // the first reading sets the turn
      worst = std::max(worst, std::abs(angle - truth * 2.0 * std::numbers::pi / n));
    }
    CHECK(worst <= 1e-12 * std::abs(truth) * 2.0 * std::numbers::pi / n + 1e-15);
  }
}

TEST_CASE("resolver: the first reading within half a turn of 0, what is not a count, or moved a quarter turn, refused") {
  ResolverUnwrap u(12);
  double a = 0.0;
  REQUIRE(u.update(2048.0, a) == ResolverUnwrap::Result::kOk);
  CHECK(a == Approx(-std::numbers::pi));  // 2048 of 4096 read as -2048
  for (double bad : {4096.0, -1.0, 0.5, std::nan(""), HUGE_VAL})
    CHECK(u.update(bad, a) == ResolverUnwrap::Result::kNotACount);
  CHECK(u.update(2048.0 + 1023.0, a) == ResolverUnwrap::Result::kOk);  // under a quarter
  CHECK(u.update(2048.0 + 1023.0 - 1024.0, a) == ResolverUnwrap::Result::kStepTooLarge);
  CHECK(a == Approx((-2048.0 + 1023.0) * 2.0 * std::numbers::pi / 4096.0));  // unchanged by the refused reading
  // Off: the reading is the angle.
  ResolverUnwrap off;
  CHECK(off.update(3.25, a) == ResolverUnwrap::Result::kOk);
  CHECK(a == 3.25);
}
