// numerically hostile but valid loops get the right answer or a clear verdict.
// References: closed forms worked by hand, bisection on L(jw) itself, and invariances (a loop
// scaled in frequency has the same margins at scaled frequencies).
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>
#include <numbers>

#include "loopsmith/lti/margins.hpp"
#include "test_util.hpp"

using namespace loopsmith::lti;
using loopsmith::test::close;

namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

double bisect(const std::function<double(double)>& f, double lo, double hi) {
  const bool rising = f(hi) > f(lo);
  for (int i = 0; i < 300; ++i) {
    const double mid = 0.5 * (lo + hi);
    ((f(mid) > 0) == rising ? hi : lo) = mid;
  }
  return 0.5 * (lo + hi);
}

// The loop with s replaced by s / c: den coefficient of s^k times c^-k; numerator and
// denominator both times gain_scale (L unchanged).
TransferFunction scaled(const TransferFunction& g, double c, double gain_scale) {
  auto scale = [&](const Polynomial& p) {
    auto d = p.descending();
    const int n = static_cast<int>(d.size()) - 1;
    for (int i = 0; i <= n; ++i) d[static_cast<std::size_t>(i)] *= gain_scale * std::pow(c, -(n - i));
    return Polynomial::from_descending(d);
  };
  return {scale(g.num()), scale(g.den())};
}

TransferFunction eq1_plant1() {
  const double z[] = {0.2};
  const double p[] = {0.06, 15.0};
  return series(TransferFunction::from_compensator_form(10000.0, z, p, 100.0),
                TransferFunction(Polynomial{0.0005311}, Polynomial{0.0007501, 0.01935, 1.0, 0.0}));
}

}  // namespace

TEST_CASE("a double pole at the origin: k (s + 1) / s^2", "[lti][hostile]") {
  const double k = 0.5;
  const auto m = margins(TransferFunction(Polynomial{k, k}, Polynomial{1.0, 0.0, 0.0}));
  // |L(jw)| = k sqrt(1 + w^2) / w^2 = 1, by bisection; PM = atan(w_gc) (phase -180 + atan w).
  const double wgc = bisect([&](double w) { return k * std::sqrt(1 + w * w) / (w * w) - 1.0; }, 1e-3, 1e3);
  CHECK(close(m.w_gain_crossover_rad_s, wgc, 1e-9));
  CHECK(close(m.phase_margin_deg, std::atan(wgc) * kDeg, 1e-9));
  CHECK(std::isinf(m.gain_margin_db));  // the phase only reaches -180 at w -> 0
  CHECK(m.closed_loop_stable);          // s^2 + k s + k
}

TEST_CASE("a pure double integrator k / s^2 is not called stable", "[lti][hostile]") {
  const auto m = margins(TransferFunction(Polynomial{4.0}, Polynomial{1.0, 0.0, 0.0}));
  // Closed loop s^2 + 4: poles at +-2j, on the axis.
  CHECK_FALSE(m.closed_loop_stable);
  CHECK(close(m.w_gain_crossover_rad_s, 2.0, 1e-12));
  CHECK(std::abs(m.phase_margin_deg) < 1e-9);
}

TEST_CASE("nearly cancelling pole-zero pairs", "[lti][hostile]") {
  const TransferFunction base(Polynomial{10.0}, Polynomial{1.0, 6.0, 11.0, 6.0});  // 10 / ((s+1)(s+2)(s+3))
  const auto m0 = margins(base);
  // A stable pair (s + 1.5 + 1e-9) / (s + 1.5) changes nothing measurable.
  const auto m1 = margins(series(base, TransferFunction(Polynomial{1.0, 1.5 + 1e-9}, Polynomial{1.0, 1.5})));
  CHECK(close(m1.gain_margin_db, m0.gain_margin_db, 1e-6));
  CHECK(close(m1.phase_margin_deg, m0.phase_margin_deg, 1e-6));
  CHECK(m1.closed_loop_stable == m0.closed_loop_stable);
  CHECK(m0.closed_loop_stable);  // GM 60/10 by hand
  CHECK(close(m0.gain_margin_db, 20 * std::log10(6.0), 1e-9));
  // An unstable pair that almost cancels, (s - 1 + 1e-9) / (s - 1): the frequency response is
  // the same, the closed loop keeps a pole near s = 1. Unstable, whatever the margins say.
  const auto m2 = margins(series(base, TransferFunction(Polynomial{1.0, -1.0 + 1e-9}, Polynomial{1.0, -1.0})));
  CHECK_FALSE(m2.closed_loop_stable);
}

TEST_CASE("coefficients from 1e-12 to 1e12: margins invariant under frequency scaling", "[lti][hostile]") {
  const auto L = eq1_plant1();
  const auto m = margins(L);
  // Coefficients spread about 1 (num and den times one factor): from below 1e-12 to above 1e12.
  auto spread = [](const TransferFunction& g) {
    double lo = INFINITY, hi = 0.0;
    for (const auto& p : {g.num().descending(), g.den().descending()})
      for (const double v : p)
        if (v != 0.0) lo = std::min(lo, std::abs(v)), hi = std::max(hi, std::abs(v));
    return std::pair{lo, hi};
  };
  auto centred = [&](double c) {
    const auto [lo, hi] = spread(scaled(L, c, 1.0));
    return scaled(L, c, 1.0 / std::sqrt(lo * hi));
  };
  for (const double c : {1e-5, 1e5}) {
    const auto Ls = centred(c);
    INFO("c = " << c);
    const auto ms = margins(Ls);
    CHECK(close(ms.gain_margin_db, m.gain_margin_db, 1e-7));
    CHECK(close(ms.phase_margin_deg, m.phase_margin_deg, 1e-7));
    CHECK(close(ms.w_gain_crossover_rad_s, c * m.w_gain_crossover_rad_s, 1e-7));
    CHECK(close(ms.w_phase_crossover_rad_s, c * m.w_phase_crossover_rad_s, 1e-7));
    CHECK(close(ms.ms_db, m.ms_db, 1e-6));
    CHECK(ms.closed_loop_stable);
  }
  // The spread is real.
  for (const double c : {1e-5, 1e5}) {
    const auto [lo, hi] = spread(centred(c));
    INFO("c = " << c << ": coefficients from " << lo << " to " << hi);
    CHECK(lo < 1e-12);
    CHECK(hi > 1e12);
  }
}

TEST_CASE("a loop with no crossover at all", "[lti][hostile]") {
  const auto m = margins(TransferFunction(Polynomial{0.1}, Polynomial{1.0, 1.0}));
  CHECK(std::isinf(m.gain_margin_db));
  CHECK(std::isinf(m.phase_margin_deg));
  CHECK(std::isinf(m.delay_margin_s));
  CHECK(std::isnan(m.w_gain_crossover_rad_s));
  CHECK(std::isnan(m.w_phase_crossover_rad_s));
  CHECK(m.closed_loop_stable);
  // |S(jw)| = |jw + 1| / |jw + 1.1| < 1, tending to 1: the peak is 0 dB.
  CHECK(m.ms_db <= 1e-9);
  CHECK(m.ms_db > -1e-3);
}

TEST_CASE("an unstable closed loop: 10 / (s + 1)^3 beyond its gain margin", "[lti][hostile]") {
  const auto m = margins(TransferFunction(Polynomial{10.0}, Polynomial{1.0, 3.0, 3.0, 1.0}));
  // Phase crossover at w = sqrt(3), |L| = 10 / 8 there: GM = 0.8, negative in dB.
  CHECK(close(m.w_phase_crossover_rad_s, std::sqrt(3.0), 1e-12));
  CHECK(close(m.gain_margin_db, 20 * std::log10(0.8), 1e-9));
  CHECK_FALSE(m.closed_loop_stable);
  CHECK(m.delay_margin_s == 0.0);
}
