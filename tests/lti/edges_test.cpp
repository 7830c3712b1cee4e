// The figures at the edges of the valid loops: coefficients scaled by 10^k for any k a double
// holds, and sampled loops converging to the continuous one as the rate grows.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "loopsmith/lti/margins.hpp"
#include "test_util.hpp"

using namespace loopsmith::lti;

namespace {

TransferFunction scaled(const TransferFunction& g, double k) {
  return {g.num() * k, g.den() * k};
}

// Relative agreement of two figures (absolute below 1).
bool agree(double a, double b, double tol) {
  if (std::isinf(a) || std::isinf(b)) return a == b;
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b);
  return std::abs(a - b) <= tol * std::max(1.0, std::abs(b));
}

void check_same(const Margins& a, const Margins& b, double tol) {
  CHECK(a.closed_loop_stable == b.closed_loop_stable);
  CHECK(agree(a.gain_margin_db, b.gain_margin_db, tol));
  CHECK(agree(a.phase_margin_deg, b.phase_margin_deg, tol));
  CHECK(agree(a.ms_db, b.ms_db, tol));
  CHECK(agree(a.w_gain_crossover_rad_s, b.w_gain_crossover_rad_s, tol));
  CHECK(agree(a.w_phase_crossover_rad_s, b.w_phase_crossover_rad_s, tol));
  CHECK(a.verified);
}

}  // namespace

TEST_CASE("edges: num and den of plant and compensator scaled by 10^k, k from -250 to 250, give the same figures") {
  // 1/(s^3 + s^2 + s) (unstable in unity feedback: GM -71.7 dB is the case that once passed
  // --require-gm 20 at 1e-200), a Table 1 plant with Eq. 1, and random loops.
  std::vector<std::pair<TransferFunction, TransferFunction>> loops;
  loops.push_back({TransferFunction(Polynomial{1.0}, Polynomial{1.0}),
                   TransferFunction(Polynomial{1.0}, Polynomial{1.0, 1.0, 1.0, 0.0})});
  const double z[] = {0.2}, p[] = {0.06, 15.0};
  loops.push_back({TransferFunction::from_compensator_form(10000.0, z, p, 100.0),
                   TransferFunction(Polynomial{0.0005311}, Polynomial{0.0007501, 0.01935, 1.0, 0.0})});
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 3.0);
  for (int i = 0; i < 6; ++i) {
    std::vector<std::complex<double>> poles{{0.0, 0.0}, {-std::pow(10.0, u(rng)), 0.0}};
    const double w = std::pow(10.0, u(rng));
    poles.push_back({-0.1 * w, w});
    poles.push_back({-0.1 * w, -w});
    const TransferFunction plant(Polynomial{std::pow(10.0, u(rng))}, Polynomial::from_roots(poles));
    const double zc[] = {std::pow(10.0, u(rng))}, pc[] = {std::pow(10.0, u(rng))};
    loops.push_back({TransferFunction::from_compensator_form(1.0, zc, pc, 0.0), plant});
  }
  for (const auto& [comp, plant] : loops) {
    const Margins ref = margins(series(comp, plant));
    const Margins ref_s = sampled_margins(comp, plant, 1.0 / 120.0);
    for (int k = -250; k <= 250; k += 50) {
      INFO("10^" << k);
      const double f = std::pow(10.0, k);
      check_same(margins(series(comp, scaled(plant, f))), ref, 1e-9);
      check_same(margins(series(scaled(comp, f), plant)), ref, 1e-9);
      check_same(sampled_margins(comp, scaled(plant, f), 1.0 / 120.0), ref_s, 1e-9);
      check_same(sampled_margins(scaled(comp, f), plant, 1.0 / 120.0), ref_s, 1e-9);
    }
  }
  // The case itself: unstable, GM -71.7 dB.
  const Margins m = margins(scaled(loops[0].second, 1e-200));
  CHECK_FALSE(m.closed_loop_stable);
}

TEST_CASE("edges: the sampled loop of Eq. 1 on Table 1 converges to the continuous one, monotonically from 120 Hz") {
  const double z[] = {0.2}, p[] = {0.06, 15.0};
  const auto comp = TransferFunction::from_compensator_form(10000.0, z, p, 100.0);
  struct P { double K, a, b; };
  for (const P& q : {P{0.0005311, 0.0007501, 0.01935}, P{0.0006001, 0.0007029, 0.007587},
                     P{0.0004086, 0.0006057, 0.02369}, P{0.0005094, 0.0004542, 0.01264}}) {
    const TransferFunction plant(Polynomial{q.K}, Polynomial{q.a, q.b, 1.0, 0.0});
    const Margins c = margins(series(comp, plant));
    double last_gm = INFINITY, last_pm = INFINITY, last_ms = INFINITY;
    for (const double rate : {120.0, 1e3, 1e4, 1e5, 1e6}) {
      INFO("K = " << q.K << ", " << rate << " Hz");
      const Margins s = sampled_margins(comp, plant, 1.0 / rate);
      const double dgm = std::abs(s.gain_margin_db - c.gain_margin_db) / c.gain_margin_db;
      const double dpm = std::abs(s.phase_margin_deg - c.phase_margin_deg) / c.phase_margin_deg;
      const double dms = std::abs(s.ms_db - c.ms_db) / c.ms_db;
      CHECK(dgm < last_gm);
      CHECK(dpm < last_pm);
      CHECK(dms < last_ms);
      last_gm = dgm, last_pm = dpm, last_ms = dms;
      if (rate == 1e6) {
        CHECK(dgm <= 1e-4);
        CHECK(dpm <= 1e-4);
        CHECK(dms <= 1e-4);
      }
    }
  }
}
