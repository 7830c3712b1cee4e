// Loops with a time delay: the margins against closed forms and against Pade approximations of
// rising order (which converge to the delayed loop's figures), and the sampled loop's delay
// against e^{-j w q T} on the unit circle.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "loopsmith/lti/margins.hpp"
#include "loopsmith/lti/state_space.hpp"
#include "test_util.hpp"

using namespace loopsmith::lti;
using C = std::complex<double>;

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = 180.0 / kPi;

Zpk delayed(const TransferFunction& g, double tau) {
  Zpk z = zpk(g);
  z.delay_s = tau;
  return z;
}

// The [n/n] Pade approximation of e^{-s tau}: Q(-s)/Q(s), Q(s) = sum_k c_k (s tau)^k with
// c_k = (2n - k)! n! / ((2n)! k! (n - k)!).
TransferFunction pade(double tau, int n) {
  std::vector<double> num(n + 1), den(n + 1);  // descending powers
  double c = 1.0;                              // c_0
  for (int k = 0; k <= n; ++k) {
    if (k > 0) c *= static_cast<double>(n - k + 1) / (static_cast<double>(k) * (2 * n - k + 1));
    const double ck = c * std::pow(tau, k);
    den[n - k] = ck;
    num[n - k] = (k % 2 ? -ck : ck);
  }
  return {Polynomial::from_descending(num), Polynomial::from_descending(den)};
}

}  // namespace

TEST_CASE("delay: K e^{-s tau} / s against its closed form") {
  // |L| = K / w: the gain crossover at w = K, the phase -90 deg - w tau: PM = 90 deg - K tau,
  // the first phase crossover at w = pi / (2 tau) with GM = w / K, the delay margin PM / K.
  for (const double K : {0.5, 2.0, 40.0})
    for (const double tau : {1e-3, 0.1, 0.5}) {
      if (K * tau >= kPi / 2) continue;
      INFO("K = " << K << ", tau = " << tau);
      const auto m = margins(delayed(TransferFunction(Polynomial{K}, Polynomial{1.0, 0.0}), tau));
      REQUIRE(m.verified);
      CHECK(m.closed_loop_stable);
      CHECK(m.w_gain_crossover_rad_s == Approx(K).epsilon(1e-10));
      CHECK(m.phase_margin_deg == Approx(90.0 - K * tau * kDeg).epsilon(1e-10));
      CHECK(m.w_phase_crossover_rad_s == Approx(kPi / (2 * tau)).epsilon(1e-10));
      CHECK(m.gain_margin_db == Approx(20 * std::log10(kPi / (2 * tau * K))).epsilon(1e-10));
      CHECK(m.delay_margin_s == Approx((kPi / 2 - K * tau) / K).epsilon(1e-10));
    }
}

TEST_CASE("delay: the closed loop of K e^{-s tau} / s is stable exactly while K tau < pi / 2") {
  for (const double r : {0.5, 1.5, 1.56, 1.58, 1.7, 3.0, 7.0}) {
    INFO("K tau = " << r);
    const auto v = closed_loop_stability(delayed(TransferFunction(Polynomial{r / 0.1}, Polynomial{1.0, 0.0}), 0.1));
    REQUIRE(v.verified);
    CHECK(v.stable == (r < kPi / 2));
  }
}

TEST_CASE("delay: Pade approximations of rising order converge to the delayed loop's margins") {
  // Table 1's plant 1 with Eq. 1 and a 30 ms transport delay.
  const double z[] = {0.2}, p[] = {0.06, 15.0};
  const TransferFunction gc = TransferFunction::from_compensator_form(10000.0, z, p, 100.0);
  const TransferFunction p1(Polynomial{0.0005311}, Polynomial{0.0007501, 0.01935, 1.0, 0.0});
  const double tau = 0.03;
  Zpk exact_loop = zpk(series(gc, p1));
  exact_loop.delay_s = tau;
  const auto exact = margins(exact_loop);
  REQUIRE(exact.verified);
  REQUIRE(exact.closed_loop_stable);
  double prev_pm = 1e9, prev_gm = 1e9;
  for (int n = 1; n <= 6; ++n) {
    INFO("Pade order " << n);
    const auto m = margins(series(series(gc, p1), pade(tau, n)));
    REQUIRE(m.verified);
    const double e_pm = std::abs(m.phase_margin_deg - exact.phase_margin_deg);
    const double e_gm = std::abs(m.gain_margin_db - exact.gain_margin_db);
    INFO("PM error " << e_pm << " deg, GM error " << e_gm << " dB");
    CHECK((e_pm <= prev_pm || e_pm < 1e-11));  // falling, until rounding
    CHECK((e_gm <= prev_gm || e_gm < 1e-11));
    if (n == 2) CHECK(e_gm > 1e-5);  // a low order is visibly off at the phase crossover: the test tells them apart
    prev_pm = e_pm;
    prev_gm = e_gm;
    CHECK(m.w_gain_crossover_rad_s == Approx(exact.w_gain_crossover_rad_s).epsilon(1e-12));  // |Pade| = 1
  }
  // The error of order n falls like (w tau)^(2n+1): at order 6 well below 1e-9.
  CHECK(prev_pm < 1e-9);
  CHECK(prev_gm < 1e-9);
  // The delay margin: the delay that is left, plus the one given, is the delay-free loop's.
  const auto free = margins(series(gc, p1));
  CHECK(exact.delay_margin_s + tau == Approx(free.delay_margin_s).epsilon(1e-10));
  CHECK(exact.phase_margin_deg == Approx(free.phase_margin_deg - free.w_gain_crossover_rad_s * tau * kDeg).epsilon(1e-10));
}

TEST_CASE("delay: a sampled plant's whole samples of delay are z^-q on the unit circle, up to 32 samples") {
  const double T = 1.0 / 120.0;
  const TransferFunction p1(Polynomial{0.0005311}, Polynomial{0.0007501, 0.01935, 1.0, 0.0});
  const Zpk g = zpk(p1);
  for (const double frac : {0.0, 0.37}) {
    const Zpk base = sampled_plant(g, T, frac * T);
    for (const int q : {1, 2, 5, 17, 32}) {
      INFO("q = " << q << ", fraction " << frac);
      const Zpk d = sampled_plant(g, T, (q + frac) * T);
      for (const double w : {0.05, 1.0, 20.0, 200.0, 370.0}) {
        const C expected = base.at(w) * std::polar(1.0, -w * q * T);
        CHECK(std::abs(d.at(w) - expected) <= 1e-12 * std::abs(expected));
      }
      // And the margins of the delayed loop: gain crossover unchanged, phase margin lower by w_c q T.
      const Zpk k = zpk_gain(2000.0, T);
      const auto m0 = margins(series(k, base)), mq = margins(series(k, d));
      REQUIRE(m0.verified);
      REQUIRE(mq.verified);
      CHECK(mq.w_gain_crossover_rad_s == Approx(m0.w_gain_crossover_rad_s).epsilon(1e-10));
      CHECK(mq.phase_margin_deg ==
            Approx(m0.phase_margin_deg - m0.w_gain_crossover_rad_s * q * T * kDeg).epsilon(0).margin(1e-7));
    }
  }
}

TEST_CASE("delay: a plant's own delay_s is its sampled form's delay") {
  const double T = 1e-3;
  Zpk g = zpk(TransferFunction(Polynomial{50.0}, Polynomial{0.02, 1.0, 0.0}));  // the DC motor
  const Zpk a = sampled_plant(g, T, 0.0025);
  g.delay_s = 0.0015;
  const Zpk b = sampled_plant(g, T, 0.001);
  for (const double w : {1.0, 100.0, 2000.0}) CHECK(std::abs(a.at(w) - b.at(w)) <= 1e-12 * std::abs(a.at(w)));
}
