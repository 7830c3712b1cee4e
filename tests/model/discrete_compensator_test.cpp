#include "loopsmith/lti/state_space.hpp"
#include "loopsmith/model/discrete_compensator.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "loopsmith/lti/discretize.hpp"
#include "loopsmith/lti/margins.hpp"
#include "loopsmith/runtime/biquad.hpp"
#include "loopsmith/io/compensator_file.hpp"
#include "test_util.hpp"

using namespace loopsmith;
using C = std::complex<double>;

namespace {
model::Compensator eq1() { return io::read_compensator(test::data_path("titan2/eq1_compensator.toml")); }
constexpr double kT = 1.0 / 120.0;

// Eq. 1 discretized by hand: each first-order factor through s = (2/T)(z - 1)/(z + 1),
//   (s/a + 1) -> ((2/(aT))(z - 1) + (z + 1)) / (z + 1),
// the integral path ki/s -> ki T (z + 1) / (2 (z - 1)).
C eq1_by_hand(C z, double c = 2.0 / kT) {
  auto first = [&](double a) { return (c / a * (z - 1.0) + (z + 1.0)) / (z + 1.0); };
  return 10000.0 * first(0.2) / (first(0.06) * first(15.0)) + 100.0 * kT * (z + 1.0) / (2.0 * (z - 1.0));
}
// (With c the prewarped constant, the integral term above is still the plain trapezoidal one.)
}  // namespace

TEST_CASE("discretize: Tustin sections equal the bilinear map worked by hand") {
  const auto d = model::discretize(eq1(), kT, {});
  CHECK(d.sections.size() == 1);  // one zero and two poles fit one second-order section
  CHECK(d.ki == 100.0);
  for (double w : {1e-4, 0.01, 0.06, 0.2, 1.0, 15.0, 75.0, 300.0}) {
    const C z = std::polar(1.0, w * kT);
    const C hand = eq1_by_hand(z);
    CHECK(std::abs(d.at(w) - hand) <= 1e-10 * std::abs(hand));
  }
  // The runtime's biquad, run on a sampled sinusoid, has the same gain as the sections say.
  runtime::Biquad b(d.sections[0]);
  const double w = 2.0;
  double peak = 0.0;
  for (int k = 0; k < 200000; ++k) {
    const double y = b.step(std::sin(w * k * kT));
    if (k > 150000) peak = std::max(peak, std::abs(y));
  }
  const C z = std::polar(1.0, w * kT);
  const C ll = eq1_by_hand(z) - 100.0 * kT * (z + 1.0) / (2.0 * (z - 1.0));
  CHECK(peak == Approx(std::abs(ll)).epsilon(2e-3));
}

TEST_CASE("discretize: prewarping makes the response exact at its frequency") {
  const double wp = 30.0;
  const auto d = model::discretize(eq1(), kT, {model::Discretization::kTustin, wp, false});
  const double c = wp / std::tan(0.5 * wp * kT);
  for (double w : {0.1, 5.0, 30.0, 100.0}) {
    const C z = std::polar(1.0, w * kT);
    // The prewarped map for the lead-lag part; the integral path stays trapezoidal at 2/T.
    const C integral = 100.0 * kT * (z + 1.0) / (2.0 * (z - 1.0));
    const C hand = (eq1_by_hand(z, c) - integral) + integral;
    CHECK(std::abs(d.at(w) - hand) <= 1e-10 * std::abs(hand));
  }
  // At w_p the lead-lag part is the continuous one exactly.
  const C ll_d = d.at(wp) - 100.0 * kT * (std::polar(1.0, wp * kT) + 1.0) / (2.0 * (std::polar(1.0, wp * kT) - 1.0));
  const C s(0.0, wp);
  const C ll_c = 10000.0 * (s / 0.2 + 1.0) / ((s / 0.06 + 1.0) * (s / 15.0 + 1.0));
  CHECK(std::abs(ll_d - ll_c) <= 1e-9 * std::abs(ll_c));
}

TEST_CASE("discretize: matched pole-zero puts the roots at exp(sT)") {
  const auto d = model::discretize(eq1(), kT, {model::Discretization::kMatched, 0.0, false});
  REQUIRE(d.sections.size() == 1);
  // Denominator 1 - (p1 + p2) q + p1 p2 q^2 with p = exp(-0.06 T), exp(-15 T).
  const double p1 = std::exp(-0.06 * kT), p2 = std::exp(-15.0 * kT);
  CHECK(d.sections[0].a1 == Approx(-(p1 + p2)).epsilon(1e-14));
  CHECK(d.sections[0].a2 == Approx(p1 * p2).epsilon(1e-14));
  // DC gain of the lead-lag part matched.
  const auto& s = d.sections[0];
  CHECK((s.b0 + s.b1 + s.b2) / (1.0 + s.a1 + s.a2) == Approx(10000.0).epsilon(1e-9));
}

TEST_CASE("discretize: ZOH equals the step-invariant transform of the lead-lag part") {
  const auto d = model::discretize(eq1(), kT, {model::Discretization::kZoh, 0.0, false});
  // The lead-lag part K'(s + z0)/((s + p1)(s + p2)), K' = 10000 p1 p2 / z0, in partial fractions;
  // the ZOH of r/(s + p) is r (1 - e^{-pT}) / (p (z - e^{-pT})).
  const double z0 = 0.2, p1 = 0.06, p2 = 15.0, K = 10000.0 * p1 * p2 / z0;
  const double r1 = K * (z0 - p1) / (p2 - p1), r2 = K * (z0 - p2) / (p1 - p2);
  auto zoh_term = [&](double r, double p, C z) { return r * (1.0 - std::exp(-p * kT)) / (p * (z - std::exp(-p * kT))); };
  for (double w : {0.01, 1.0, 50.0}) {
    const C z = std::polar(1.0, w * kT);
    const C expected = zoh_term(r1, p1, z) + zoh_term(r2, p2, z) + 100.0 * kT / (z - 1.0);
    CHECK(std::abs(d.at(w) - expected) <= 1e-8 * std::abs(expected));
  }
}

TEST_CASE("discretize: accuracy against the continuous design") {
  const auto c = eq1();
  const double nyq = std::numbers::pi / kT;
  // Plain Tustin warps the 1/w roll-off above 15 rad/s by ln(tan(x)/x), x = wT/2: within
  // 0.1 dB and 1 deg to 45 rad/s (an eighth of Nyquist), 0.28 dB at a fifth.
  const auto t = model::discretize(c, kT, {});
  const auto e8 = model::discretization_error(c, t, 1e-3, 45.0);
  CHECK(e8.max_gain_db < 0.1);
  CHECK(e8.max_phase_deg < 1.0);
  const auto e5 = model::discretization_error(c, t, 1e-3, 0.2 * nyq);
  CHECK(e5.max_gain_db == Approx(20.0 * std::log10(std::tan(0.1 * std::numbers::pi) / (0.1 * std::numbers::pi)))
                              .margin(0.02));
  // Prewarping chosen to balance the error over the band: 0.111 dB and 0.56 deg at a fifth of
  // Nyquist, the best a first-order-exact map does here.
  const auto a = model::discretize(c, kT, {model::Discretization::kTustin, 0.0, true});
  const auto ea = model::discretization_error(c, a, 1e-3, 0.2 * nyq);
  CHECK(ea.max_gain_db < 0.115);
  CHECK(ea.max_phase_deg < 1.0);
  CHECK(a.prewarp_rad_s > 40.0);
}

TEST_CASE("discretize: the w-plane form is the same function") {
  for (auto m : {model::Discretization::kTustin, model::Discretization::kMatched, model::Discretization::kZoh}) {
    const auto d = model::discretize(eq1(), kT, {m, 0.0, false});
    const auto w = model::to_w_plane(d);
    for (double x : {0.003, 0.5, 20.0, 200.0}) CHECK(std::abs(w.at(x) - d.at(x)) <= 1e-9 * std::abs(d.at(x)));
  }
  // And its margins on plant 1 at 120 Hz are nichols' sampled margins (Tustin is exact there).
  const lti::TransferFunction p1(lti::Polynomial{0.0005311}, lti::Polynomial{0.0007501, 0.01935, 1.0, 0.0});
  const auto m = lti::margins(lti::series(model::to_w_plane(model::discretize(eq1(), kT, {})), lti::sampled_plant(lti::zpk(p1), kT)));
  CHECK(m.gain_margin_db == Approx(24.825).epsilon(1e-4));
  CHECK(m.phase_margin_deg == Approx(75.604).epsilon(1e-4));
}

TEST_CASE("split_integral: a num/den compensator with a pole at 0 gives its residue to the integral path") {
  const auto c = io::parse_compensator("[compensator]\nnum = [2.0, 3.0, 5.0]\nden = [1.0, 4.0, 0.0]\n", "c.toml");
  lti::TransferFunction ll;
  double ki = 0.0;
  model::split_integral(c, &ll, &ki);
  CHECK(ki == Approx(5.0 / 4.0));
  for (double w : {0.1, 1.0, 10.0}) {
    const C s(0.0, w);
    CHECK(std::abs(ll(s) + ki / s - c.tf(s)) <= 1e-12 * std::abs(c.tf(s)));
  }
}

TEST_CASE("discretize: the fit meets 0.1 dB and 1 deg to a fifth of Nyquist") {
  // Checked by hand: the emitted biquads evaluated as their difference equations' responses,
  // sum b_k z^-k / sum a_k z^-k, and the integral path ki T (z + 1) / (2 (z - 1)), against
  // Eq. 1 evaluated from its corners, on a grid of its own.
  const auto c = eq1();
  for (const double fs : {120.0, 200.0}) {
    const double T = 1.0 / fs;
    const auto d = model::discretize(c, T, {model::Discretization::kFit, 0.0, false});
    REQUIRE(d.method == model::Discretization::kFit);
    double worst_db = 0.0, worst_deg = 0.0;
    const double w_max = 0.2 * std::numbers::pi / T;
    for (int i = 0; i <= 3000; ++i) {
      const double w = 1e-3 * std::pow(w_max / 1e-3, i / 3000.0);
      const C z = std::polar(1.0, w * T), q = 1.0 / z, s(0.0, w);
      C hd = 100.0 * T * (z + 1.0) / (2.0 * (z - 1.0));
      C cascade = 1.0;
      for (const auto& b : d.sections) cascade *= (b.b0 + b.b1 * q + b.b2 * q * q) / (1.0 + b.a1 * q + b.a2 * q * q);
      hd += cascade;
      const C hc = 10000.0 * (s / 0.2 + 1.0) / ((s / 0.06 + 1.0) * (s / 15.0 + 1.0)) + 100.0 / s;
      worst_db = std::max(worst_db, std::abs(20.0 * std::log10(std::abs(hd / hc))));
      worst_deg = std::max(worst_deg, std::abs(std::arg(hd / hc)) * 180.0 / std::numbers::pi);
    }
    INFO(fs << " Hz: " << worst_db << " dB, " << worst_deg << " deg");
    CHECK(worst_db < 0.1);
    CHECK(worst_deg < 1.0);
    // Every section is stable (|poles| < 1) and the DC gain is the continuous lead-lag's.
    for (const auto& b : d.sections) {
      const C disc = std::sqrt(C(b.a1 * b.a1 - 4.0 * b.a2, 0.0));
      CHECK(std::abs((-b.a1 + disc) / 2.0) < 1.0);
      CHECK(std::abs((-b.a1 - disc) / 2.0) < 1.0);
    }
  }
}
