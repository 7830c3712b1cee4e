// sweep plan's excitation, checked against its definition by independent measurements of the
// signal: zero-crossing frequencies, amplitudes, continuity, limits.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "loopsmith/error.hpp"
#include "loopsmith/ident/excitation.hpp"
#include "test_util.hpp"

using namespace loopsmith;
constexpr double kPi = std::numbers::pi;

TEST_CASE("stepped sine: log-spaced whole-cycle steps, continuous, within the limit", "[ident][excitation]") {
  ident::SteppedSineOptions o;
  o.steps = 7;
  o.w_min_rad_s = 3.0;
  o.w_max_rad_s = 90.0;
  const auto e = ident::stepped_sine(o);
  const auto w = ident::step_frequencies(o);
  REQUIRE(w.size() == 7);
  CHECK(w.front() == Approx(3.0));
  CHECK(w.back() == Approx(90.0));
  for (std::size_t i = 1; i < w.size(); ++i) CHECK(w[i] / w[i - 1] == Approx(std::pow(30.0, 1.0 / 6.0)));
  const double T = 1.0 / o.sample_rate_hz;
  double steepest = 0.0;
  for (std::size_t k = 0; k < e.u.size(); ++k) {
    CHECK(std::abs(e.u[k]) <= o.limit_counts);
    CHECK(e.t[k] == Approx(static_cast<double>(k) * T));
    if (k > 0) steepest = std::max(steepest, std::abs(e.u[k] - e.u[k - 1]) / (o.amplitude_counts * e.w_rad_s[k] * T));
  }
  // No jumps anywhere (step edges included): a sample-to-sample change never exceeds A w T.
  CHECK(steepest <= 1.0 + 1e-9);
  // Each step lasts whole cycles of at least the dwell + settle asked for, and the last cycle
  // of each step is at the full amplitude.
  std::size_t a = 0;
  for (std::size_t k = 1; k <= e.u.size(); ++k)
    if (k == e.u.size() || e.w_rad_s[k] != e.w_rad_s[a]) {
      const double ws = e.w_rad_s[a];
      const double cycles = static_cast<double>(k - a) * T * ws / (2 * kPi);
      CHECK(cycles >= o.settle_cycles + o.dwell_cycles - 1.0);
      CHECK(static_cast<double>(k - a) * T >= o.settle_min_s + o.dwell_min_s - 2 * T);
      double peak = 0.0;
      const auto last_cycle = static_cast<std::size_t>(2 * kPi / ws / T);
      for (std::size_t i = k - std::min(last_cycle, k - a); i < k; ++i) peak = std::max(peak, std::abs(e.u[i]));
      CHECK(peak <= o.amplitude_counts);
      CHECK(peak >= o.amplitude_counts * std::cos(ws * T / 2) - 1e-9);
      a = k;
    }
}

TEST_CASE("stepped sine: amplitude scheduled for a target position amplitude", "[ident][excitation]") {
  const lti::TransferFunction p({0.0005311}, {0.0007501, 0.01935, 1.0, 0.0});
  ident::SteppedSineOptions o;
  o.target_amplitude_rad = 0.02;
  const auto e = ident::stepped_sine(o, &p);
  const auto w = ident::step_frequencies(o);
  REQUIRE(e.step_amplitude.size() == w.size());
  for (std::size_t i = 0; i < w.size(); ++i) {
    // |P(jw)| by hand: K / (w |1 - a w^2 + j b w|).
    const double g = 0.0005311 / (w[i] * std::hypot(1.0 - 0.0007501 * w[i] * w[i], 0.01935 * w[i]));
    CHECK(e.step_amplitude[i] == Approx(std::clamp(0.02 / g, 10.0, 1000.0)));
  }
  CHECK_THROWS_AS(ident::stepped_sine(o, nullptr), UsageError);
}

TEST_CASE("log chirp: zero crossings follow w1 exp(t / L)", "[ident][excitation]") {
  ident::ChirpOptions o;
  o.duration_s = 60.0;
  o.sample_rate_hz = 1000.0;
  const auto e = ident::log_chirp(o);
  const double L = o.duration_s / std::log(o.w_max_rad_s / o.w_min_rad_s);
  std::vector<double> c;
  for (std::size_t k = 1; k < e.u.size(); ++k)
    if ((e.u[k] > 0) != (e.u[k - 1] > 0) && e.u[k - 1] != 0.0)
      c.push_back(e.t[k - 1] + (e.t[k] - e.t[k - 1]) * e.u[k - 1] / (e.u[k - 1] - e.u[k]));
  REQUIRE(c.size() > 100);
  int checked = 0;
  for (std::size_t i = 1; i + 1 < c.size(); i += 7) {
    const double tm = 0.5 * (c[i] + c[i + 1]);
    if (tm < o.taper_s || tm > o.duration_s - o.taper_s) continue;
    CHECK(kPi / (c[i + 1] - c[i]) == Approx(o.w_min_rad_s * std::exp(tm / L)).epsilon(0.01));
    ++checked;
  }
  CHECK(checked > 50);
  for (const double u : e.u) CHECK(std::abs(u) <= o.amplitude_counts);
  CHECK(e.u.front() == 0.0);
  CHECK(std::abs(e.u.back()) < 1e-9);
}

TEST_CASE("excitation options that break a rule are usage errors", "[ident][excitation][bad]") {
  ident::SteppedSineOptions o;
  o.w_max_rad_s = 400.0;  // above Nyquist at 120 Hz (377 rad/s)
  CHECK_THROWS_WITH(ident::stepped_sine(o), Catch::Contains("Nyquist"));
  o = {};
  o.w_min_rad_s = -1.0;
  CHECK_THROWS_AS(ident::stepped_sine(o), UsageError);
  o = {};
  o.steps = 0;
  CHECK_THROWS_AS(ident::stepped_sine(o), UsageError);
  o = {};
  o.settle_cycles = 10.0;  // more than 40 % of a step
  CHECK_THROWS_AS(ident::stepped_sine(o), UsageError);
  o = {};
  o.amplitude_counts = 1500.0;  // above the limit
  CHECK_THROWS_AS(ident::stepped_sine(o), UsageError);
  ident::ChirpOptions c;
  c.taper_s = 100.0;
  CHECK_THROWS_AS(ident::log_chirp(c), UsageError);
  c = {};
  c.sample_rate_hz = 0.0;
  CHECK_THROWS_AS(ident::log_chirp(c), UsageError);
}

TEST_CASE("a plan past the sample limit is refused before any of it is made", "[ident][excitation][bad]") {
  // The issue: --sample-rate 1e9 grew past 1.3 GB, --w-min 1e-5 past 3 GB before bad_alloc.
  // The stepped plan's length by hand: 30 steps, each ceil(max(2, 0.6 s/P)) + ceil(max(4, 1.5 s/P))
  // periods; at 1e9 Hz that is 155 s, 1.55e11 samples.
  ident::SteppedSineOptions fast;
  fast.sample_rate_hz = 1e9;
  CHECK_THROWS_WITH(ident::stepped_sine(fast), Catch::Contains("1.55e+11 samples: more than the 20000000"));
  ident::SteppedSineOptions slow;
  slow.w_min_rad_s = 1e-5;
  CHECK_THROWS_AS(ident::stepped_sine(slow), UsageError);
  ident::ChirpOptions chirp;
  chirp.sample_rate_hz = 1000.0;
  chirp.duration_s = 20001.0;  // 2.0001e7 samples
  CHECK_THROWS_WITH(ident::log_chirp(chirp), Catch::Contains("the chirp plan"));
  chirp.duration_s = 19999.0;  // just under: made (20 million samples at 1 kHz are 5.6 h)
  CHECK(ident::log_chirp(chirp).t.size() == 19'999'001);
}
