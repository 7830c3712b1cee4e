#include "loopsmith/lti/margins.hpp"

#include <algorithm>
#include <catch2/catch.hpp>
#include <functional>
#include <numbers>
#include <random>

#include "loopsmith/lti/discretize.hpp"
#include "test_util.hpp"

using namespace loopsmith::lti;
using loopsmith::test::close;
using C = std::complex<double>;

namespace {

double gm_ratio(const Margins& m) { return std::pow(10.0, m.gain_margin_db / 20.0); }

TransferFunction eq1() {
  const double z[] = {0.2};
  const double p[] = {0.06, 15.0};
  return TransferFunction::from_compensator_form(10000.0, z, p, 100.0);
}

TransferFunction third_order(double K, double a, double b) {
  return {Polynomial{K}, Polynomial{a, b, 1.0, 0.0}};
}

// The second, independent method: a dense log grid of L(jw), sign changes of log|L| and of
// Im L, each refined by bisection on L itself.
struct GridMargins {
  std::vector<double> w_gain, pm;
  std::vector<double> w_phase, gm_db;
  double ms_db = 0.0;
};

double bisect(const std::function<double(double)>& f, double lo, double hi) {
  double flo = f(lo);
  for (int i = 0; i < 200 && hi - lo > 1e-15 * hi; ++i) {
    const double mid = std::sqrt(lo * hi);
    const double fm = f(mid);
    if ((fm < 0) == (flo < 0)) {
      lo = mid;
      flo = fm;
    } else {
      hi = mid;
    }
  }
  return std::sqrt(lo * hi);
}

GridMargins grid_margins(const std::function<C(double)>& L, double w_lo, double w_hi, int n) {
  GridMargins g;
  auto lmag = [&](double w) { return std::log(std::abs(L(w))); };
  auto imag = [&](double w) { return L(w).imag(); };
  double prev_w = w_lo;
  C prev = L(w_lo);
  double smax = 0.0;
  double w_smax = w_lo;
  for (int i = 1; i < n; ++i) {
    const double w = w_lo * std::pow(w_hi / w_lo, static_cast<double>(i) / (n - 1));
    const C l = L(w);
    if ((std::log(std::abs(l)) < 0) != (std::log(std::abs(prev)) < 0)) {
      const double wc = bisect(lmag, prev_w, w);
      g.w_gain.push_back(wc);
      double pm = 180.0 + std::arg(L(wc)) * 180.0 / std::numbers::pi;
      if (pm > 180.0) pm -= 360.0;
      g.pm.push_back(pm);
    }
    if ((l.imag() < 0) != (prev.imag() < 0)) {
      const double wc = bisect(imag, prev_w, w);
      const C lc = L(wc);
      if (lc.real() < 0) {
        g.w_phase.push_back(wc);
        g.gm_db.push_back(-20.0 * std::log10(std::abs(lc)));
      }
    }
    const double s = 1.0 / std::abs(1.0 + l);
    if (s > smax) {
      smax = s;
      w_smax = w;
    }
    prev = l;
    prev_w = w;
  }
  // Refine the sensitivity peak by golden-section search around the grid maximum.
  double a = w_smax / 1.01;
  double b = w_smax * 1.01;
  auto sens = [&](double w) { return 1.0 / std::abs(1.0 + L(w)); };
  for (int i = 0; i < 100; ++i) {
    const double m1 = a + 0.382 * (b - a);
    const double m2 = a + 0.618 * (b - a);
    if (sens(m1) > sens(m2)) b = m2; else a = m1;
  }
  g.ms_db = 20.0 * std::log10(std::max(smax, sens(0.5 * (a + b))));
  return g;
}

void check_against_grid(const Margins& m, const GridMargins& g) {
  REQUIRE(m.gain_crossings.size() == g.w_gain.size());
  for (std::size_t i = 0; i < g.w_gain.size(); ++i) {
    CHECK(close(m.gain_crossings[i].w_rad_s, g.w_gain[i], 1e-8));
    CHECK(m.gain_crossings[i].phase_margin_deg == Approx(g.pm[i]).margin(1e-7));
  }
  std::vector<PhaseCrossing> inner;
  for (const auto& c : m.phase_crossings)
    if (c.w_rad_s > 0.0 && std::isfinite(c.w_rad_s)) inner.push_back(c);
  REQUIRE(inner.size() == g.w_phase.size());
  for (std::size_t i = 0; i < g.w_phase.size(); ++i) {
    CHECK(close(inner[i].w_rad_s, g.w_phase[i], 1e-8));
    CHECK(inner[i].gain_margin_db == Approx(g.gm_db[i]).margin(1e-7));
  }
  CHECK(m.ms_db == Approx(g.ms_db).margin(1e-6));
}

}  // namespace

TEST_CASE("margins: reference 1/(s^3+2s^2+3s+4)") {
  const auto m = margins(TransferFunction(Polynomial{1.0}, Polynomial{1.0, 2.0, 3.0, 4.0}));
  CHECK(close(gm_ratio(m), 2.0, 1e-6));
  CHECK(close(m.gain_margin_db, 6.0206, 1e-4));
  CHECK(close(m.w_phase_crossover_rad_s, 1.7321, 1e-4));
  CHECK(m.gain_crossings.empty());
  CHECK(std::isinf(m.phase_margin_deg));
  CHECK(m.closed_loop_stable);
}

TEST_CASE("margins: reference 8.75(4s^2+0.4s+1)/((100s+1)(s^2+0.22s+1)(s^2/100+0.008s+1))") {
  const Polynomial num = 8.75 * Polynomial{4.0, 0.4, 1.0};
  const Polynomial den = Polynomial{100.0, 1.0} * Polynomial{1.0, 0.22, 1.0} * Polynomial{0.01, 0.008, 1.0};
  const auto m = margins(TransferFunction(num, den));
  CHECK(close(gm_ratio(m), 2.2716, 1e-4));
  CHECK(close(m.w_phase_crossover_rad_s, 10.0053, 1e-4));
  CHECK(close(m.phase_margin_deg, 97.5941, 1e-4));
  CHECK(close(m.w_gain_crossover_rad_s, 0.0850, 1e-3));  // given to 3 significant digits
  CHECK(m.gain_crossings.size() == 3);  // all crossings are listed, the smallest |PM| chosen
}

TEST_CASE("margins: reference 25/(s^3+10s^2+10s+10) with delay margin") {
  const auto m = margins(TransferFunction(Polynomial{25.0}, Polynomial{1.0, 10.0, 10.0, 10.0}));
  CHECK(close(gm_ratio(m), 3.6, 1e-5));
  CHECK(close(m.gain_margin_db, 11.126, 1e-4));
  CHECK(close(m.w_phase_crossover_rad_s, 3.1623, 1e-4));
  CHECK(close(m.phase_margin_deg, 29.1104, 1e-4));
  CHECK(close(m.w_gain_crossover_rad_s, 1.7844, 1e-4));
  CHECK(close(m.delay_margin_s, 0.2847, 1e-3));
}

TEST_CASE("margins: closed form of K/(a s^3 + b s^2 + s)") {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.5, 1.5);
  for (int i = 0; i < 500; ++i) {
    const double K = 0.0005311 * u(rng) * 1e4;  // with a proportional gain so that margins are finite
    const double a = 0.0007501 * u(rng);
    const double b = 0.01935 * u(rng);
    const auto m = margins(third_order(K, a, b));
    CHECK(close(m.w_phase_crossover_rad_s, 1.0 / std::sqrt(a), 1e-12));
    CHECK(close(gm_ratio(m), b / (a * K), 1e-10));
  }
}

TEST_CASE("margins: Eq. 1 on Table 1 plant 1, continuous and sampled at 120 Hz") {
  const auto gc = eq1();
  const auto p1 = third_order(0.0005311, 0.0007501, 0.01935);
  const auto mc = margins(series(gc, p1));
  CHECK(close(mc.gain_margin_db, 25.463, 1e-4));
  CHECK(close(mc.w_phase_crossover_rad_s, 22.021, 1e-4));
  CHECK(close(mc.phase_margin_deg, 75.987, 1e-4));
  CHECK(close(mc.w_gain_crossover_rad_s, 1.6044, 1e-4));
  CHECK(mc.closed_loop_stable);

  const auto ms = sampled_margins(gc, p1, 1.0 / 120.0);
  CHECK(close(ms.gain_margin_db, 24.825, 1e-4));
  CHECK(close(ms.w_phase_crossover_rad_s, 20.672, 1e-4));
  CHECK(close(ms.phase_margin_deg, 75.604, 1e-4));
  CHECK(ms.closed_loop_stable);
}

TEST_CASE("margins: the delay margin puts the gain crossover on -1") {
  const auto m = margins(series(eq1(), third_order(0.0005311, 0.0007501, 0.01935)));
  const auto L = series(eq1(), third_order(0.0005311, 0.0007501, 0.01935));
  const C l = L.at(m.w_gain_crossover_rad_s) * std::polar(1.0, -m.w_gain_crossover_rad_s * m.delay_margin_s);
  CHECK(std::abs(l + 1.0) < 1e-9);
}

TEST_CASE("margins: an unstable closed loop is reported unstable, never healthy") {
  // s^3 + s^2 + s + 10: Routh 1*1 - 10 < 0.
  const auto m = margins(TransferFunction(Polynomial{10.0}, Polynomial{1.0, 1.0, 1.0, 0.0}));
  CHECK_FALSE(m.closed_loop_stable);
  CHECK(m.gain_margin_db < 0.0);
  CHECK(m.delay_margin_s == 0.0);
  // Eq. 1 with ten times the gain on plant 2 (GM 24 dB is exceeded).
  const auto gc = TransferFunction(20.0 * eq1().num(), eq1().den());
  const auto m2 = margins(series(gc, third_order(0.0006001, 0.0007029, 0.007587)));
  CHECK_FALSE(m2.closed_loop_stable);
  const auto m3 = sampled_margins(gc, third_order(0.0006001, 0.0007029, 0.007587), 1.0 / 120.0);
  CHECK_FALSE(m3.closed_loop_stable);
}

TEST_CASE("margins: stability agrees with the closed-loop poles on random loops") {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.5, 1.5);
  std::uniform_real_distribution<double> g(0.0, 2.5);
  int unstable = 0;
  for (int i = 0; i < 2000; ++i) {
    const double k = std::pow(10.0, g(rng));  // up to 300x Eq. 1's gain
    const auto gc = TransferFunction(k * eq1().num(), eq1().den());
    const auto L = series(gc, third_order(0.0005311 * u(rng), 0.0007501 * u(rng), 0.01935 * u(rng)));
    const auto m = margins(L);
    bool stable = true;
    for (const auto& r : (L.den() + L.num()).roots()) stable = stable && r.real() < 0.0;
    CHECK(m.closed_loop_stable == stable);
    unstable += !stable;
  }
  CHECK(unstable > 100);
  CHECK(unstable < 1900);
}

TEST_CASE("margins: a dense frequency grid agrees on thousands of random loops") {
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> u(0.5, 1.5);
  std::uniform_real_distribution<double> lg(-1.0, 1.0);
  for (int i = 0; i < 2000; ++i) {
    // Eq. 1's structure with random corners and gains, on a plant within +-50 % of plant 1.
    const double zc[] = {0.2 * u(rng)};
    const double pc[] = {0.06 * u(rng), 15.0 * u(rng)};
    const auto gc = TransferFunction::from_compensator_form(1e4 * std::pow(10.0, lg(rng)), zc, pc, 100.0 * u(rng));
    const auto L = series(gc, third_order(0.0005311 * u(rng), 0.0007501 * u(rng), 0.01935 * u(rng)));
    const auto m = margins(L);
    const auto g = grid_margins([&](double w) { return L.at(w); }, 1e-4, 1e4, 20000);
    check_against_grid(m, g);
  }
}

TEST_CASE("margins: sampled loops agree with a grid on the z-domain response") {
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> u(0.5, 1.5);
  std::uniform_real_distribution<double> lg(-1.0, 0.7);
  for (double fs : {120.0, 200.0, 60.0}) {
    const double T = 1.0 / fs;
    for (int i = 0; i < 300; ++i) {
      const double zc[] = {0.2 * u(rng)};
      const double pc[] = {0.06 * u(rng), 15.0 * u(rng)};
      const auto gc = TransferFunction::from_compensator_form(1e4 * std::pow(10.0, lg(rng)), zc, pc, 100.0 * u(rng));
      const double K = 0.0005311 * u(rng), a = 0.0007501 * u(rng), b = 0.01935 * u(rng);
      const auto m = sampled_margins(gc, third_order(K, a, b), T);
      // Independent: Tustin as the complex substitution s = (2/T)(z-1)/(z+1), the plant by the
      // partial-fraction ZOH, both evaluated at z = exp(jwT).
      auto L = [&](double w) {
        const C z = std::polar(1.0, w * T);
        return gc((2.0 / T) * (z - 1.0) / (z + 1.0)) * loopsmith::test::zoh_third_order_by_hand(K, a, b, T, z);
      };
      const auto g = grid_margins(L, 1e-4, std::numbers::pi / T * (1 - 1e-9), 20000);
      check_against_grid(m, g);
    }
  }
}

namespace {

// Equal figures: the same infinity, or within tol.
bool same(double a, double b, double tol) { return a == b || std::abs(a - b) < tol; }

// polynomial_margins against margins() on one loop: the same crossings, figures and verdict.
void check_polynomial_route(const TransferFunction& L, double coefficient_scale, int* answered) {
  const Margins full = margins(L);
  REQUIRE(full.verified);
  const TransferFunction scaled(L.num() * coefficient_scale, L.den() * coefficient_scale);
  const auto fast = polynomial_margins(expand(scaled, expand(zpk(L)).scale));
  if (!fast) return;
  ++*answered;
  INFO("loop num " << L.num().ascending().front() << ", scale " << coefficient_scale);
  CHECK(fast->closed_loop_stable == full.closed_loop_stable);
  REQUIRE(fast->gain_crossings.size() == full.gain_crossings.size());
  REQUIRE(fast->phase_crossings.size() == full.phase_crossings.size());
  for (std::size_t i = 0; i < full.gain_crossings.size(); ++i) {
    CHECK(close(fast->gain_crossings[i].w_rad_s, full.gain_crossings[i].w_rad_s, 1e-9));
    CHECK(std::abs(fast->gain_crossings[i].phase_margin_deg - full.gain_crossings[i].phase_margin_deg) < 1e-7);
  }
  for (std::size_t i = 0; i < full.phase_crossings.size(); ++i) {
    CHECK(close(fast->phase_crossings[i].w_rad_s, full.phase_crossings[i].w_rad_s, 1e-9));
    CHECK(std::abs(fast->phase_crossings[i].gain_margin_db - full.phase_crossings[i].gain_margin_db) < 1e-7);
  }
  CHECK(same(fast->gain_margin_db, full.gain_margin_db, 1e-7));
  CHECK(same(fast->phase_margin_deg, full.phase_margin_deg, 1e-7));
  CHECK(same(fast->ms_db, full.ms_db, 1e-7));
  CHECK((fast->delay_margin_s == full.delay_margin_s || close(fast->delay_margin_s, full.delay_margin_s, 1e-8)));
}

}  // namespace

TEST_CASE("margins: the polynomial route agrees with the factored one, off Eq. 1 and at 1e+-200") {
  std::mt19937 rng(77);
  std::uniform_real_distribution<double> u(0.5, 1.5);
  std::uniform_real_distribution<double> lg(-1.5, 2.5);
  int answered = 0, total = 0, unstable = 0, several = 0;
  for (int i = 0; i < 600; ++i) {
    const double zc[] = {0.2 * u(rng)};
    const double pc[] = {0.06 * u(rng), 15.0 * u(rng)};
    const double k = 1e4 * std::pow(10.0, lg(rng));
    // Eq. 1 (an integral near 0.06), a compensator without one (a lead alone), and Eq. 1 on a
    // plant with a lightly damped resonance (several gain crossovers).
    const auto eq1_like = TransferFunction::from_compensator_form(k, zc, pc, 100.0 * u(rng));
    const TransferFunction lead(Polynomial{k * 0.05 * u(rng), k}, Polynomial{0.01 * u(rng), 1.0});
    const TransferFunction plant = third_order(0.0005311 * u(rng), 0.0007501 * u(rng), 0.01935 * u(rng));
    const double wr = 20.0 * u(rng), zr = 0.02 * u(rng);
    const TransferFunction resonant(Polynomial{0.0005311}, Polynomial{0.0007501, 0.01935, 1.0, 0.0} *
                                                               Polynomial{1.0 / (wr * wr), 2.0 * zr / wr, 1.0});
    const TransferFunction type0(Polynomial{0.0005311 * u(rng)}, Polynomial{0.0007501, 0.01935 * u(rng), 1.0, 0.3 * u(rng)});
    for (const auto& L : {series(eq1_like, plant), series(lead, plant), series(eq1_like, resonant), series(lead, type0)})
      for (double s : {1.0, 1e-200, 1e200}) {
        ++total;
        check_polynomial_route(L, s, &answered);
        if (s == 1.0) {
          const auto m = margins(L);
          unstable += !m.closed_loop_stable;
          several += m.gain_crossings.size() > 1;
        }
      }
  }
  // The route answers nearly always (it declines a tangency), on stable and unstable loops and
  // loops with several crossovers alike.
  CHECK(answered > 0.98 * total);
  CHECK(unstable > 100);
  CHECK(several > 100);
}

TEST_CASE("margins: SeriesMargins from a plant's coefficients is polynomial_margins of the series") {
  // The Monte Carlo's route (the compensator expanded once, each plant's coefficients scaled and
  // multiplied in fixed buffers) against the expansions multiplied as polynomials; and the
  // crossings' storage reused from loop to loop leaves nothing of the previous loop behind.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.5, 1.5);
  const TransferFunction gc = eq1();
  const TransferFunction p0 = third_order(0.0005311, 0.0007501, 0.01935);
  const double scale = expand(zpk(series(gc, p0))).scale;
  const SeriesMargins with_comp(&gc, scale), alone(nullptr, scale);
  const ExpandedLoop comp = expand(gc, scale);
  Margins reused;
  int compared = 0;
  for (int i = 0; i < 400; ++i) {
    const double wr = 20.0 * u(rng), zr = 0.05 * u(rng);
    const TransferFunction plant = i % 2 == 0 ? third_order(0.0005311 * u(rng), 0.0007501 * u(rng), 0.01935 * u(rng))
                                              : TransferFunction(Polynomial{0.0005311 * u(rng)},
                                                                 Polynomial{0.0007501, 0.01935 * u(rng), 1.0, 0.0} *
                                                                     Polynomial{1.0 / (wr * wr), 2.0 * zr / wr, 1.0});
    for (const bool c : {true, false}) {
      const auto want = polynomial_margins(c ? series(comp, expand(plant, scale)) : expand(plant, scale));
      const bool got = (c ? with_comp : alone)(plant.num().ascending(), plant.den().ascending(), reused);
      REQUIRE(got == want.has_value());
      if (!got) continue;
      ++compared;
      CHECK(reused.closed_loop_stable == want->closed_loop_stable);
      REQUIRE(reused.gain_crossings.size() == want->gain_crossings.size());
      REQUIRE(reused.phase_crossings.size() == want->phase_crossings.size());
      for (std::size_t k = 0; k < want->gain_crossings.size(); ++k)
        CHECK(close(reused.gain_crossings[k].w_rad_s, want->gain_crossings[k].w_rad_s, 1e-12));
      for (std::size_t k = 0; k < want->phase_crossings.size(); ++k)
        CHECK(close(reused.phase_crossings[k].w_rad_s, want->phase_crossings[k].w_rad_s, 1e-12));
      CHECK(same(reused.gain_margin_db, want->gain_margin_db, 1e-10));
      CHECK(same(reused.phase_margin_deg, want->phase_margin_deg, 1e-10));
      // (|1 + L|^2 is evaluated from its expanded coefficients: near instability, where |1 + L| is
      // small, the two routes' last-bit differences grow as 1 / |1 + L|^2)
      CHECK(same(reused.ms_db, want->ms_db, 1e-10 + 1e-12 * std::pow(10.0, want->ms_db / 10.0)));
      CHECK(same(reused.delay_margin_s, want->delay_margin_s, 1e-12 * std::max(1.0, want->delay_margin_s)));
    }
  }
  CHECK(compared > 780);
}

TEST_CASE("margins: the peak sensitivity where the best candidate's minimum is not the lowest") {
  // Table 1's second plant (damping 0.14) under Eq. 1: |1 + L| is lowest near the gain crossover,
  // but the candidate of least |1 + L| is the phase crossover, next to the resonance's shallower
  // minimum. The answer against a dense grid of |1 + L| refined by golden section, and against the
  // factored route; and on the same loop with the resonance sharpened (damping 0.02 to 0.3).
  for (const double c1 : {0.007587, 0.0011, 0.003, 0.015}) {
    const TransferFunction L = series(eq1(), third_order(0.0006001, 0.0007029, c1));
    INFO("s coefficient " << c1);
    const auto fast = polynomial_margins(expand(zpk(L)));
    REQUIRE(fast);
    if (c1 == 0.007587) {
      // The case this test is about: the phase crossover (28.7 rad/s) is the candidate nearer -1,
      // next to a shallow minimum of |1 + L| at the resonance (0.938 at 32 rad/s); the lowest
      // (0.904) is at 8.1 rad/s, between it and the gain crossover (1.8 rad/s).
      REQUIRE(fast->gain_crossings.size() == 1);
      REQUIRE(fast->phase_crossings.size() == 1);
      const double wg = fast->gain_crossings[0].w_rad_s, wp = fast->phase_crossings[0].w_rad_s;
      CHECK(std::abs(1.0 + L.at(wp)) < std::abs(1.0 + L.at(wg)));
      CHECK(fast->w_ms_rad_s > 2.0 * wg);
      CHECK(fast->w_ms_rad_s < 0.5 * wp);
    }
    const auto g = grid_margins([&](double w) { return L.at(w); }, 1e-4, 1e4, 40000);
    CHECK(fast->ms_db == Approx(g.ms_db).margin(1e-7));
    CHECK(fast->ms_db == Approx(margins(L).ms_db).margin(1e-9));
  }
}
