// Margins with error bars (analysis/uncertainty.hpp) against closed forms: K e^{-s tau}/s with K
// uncertain, whose PM = 90 - K tau (deg: linear in K), GM = 20 log10(pi / (2 tau K)) and
// DM = pi/(2K) - tau are monotone in K, so the first-order deviation and the cloud's quantiles
// are known exactly; the unstable share of the cloud is the normal probability of K tau > pi/2;
// first order and Monte Carlo agree on the sampled loop of Eq. 1's sections with a correlated
// covariance; the plant set's covariance is read exactly or refused.
#include <catch2/catch.hpp>

#include <cmath>
#include <fmt/format.h>
#include <numbers>
#include <random>

#include "loopsmith/analysis/uncertainty.hpp"
#include "loopsmith/model/nonlinearity.hpp"
#include "loopsmith/error.hpp"
#include "loopsmith/io/compensator_file.hpp"
#include "loopsmith/io/gain_file.hpp"
#include "loopsmith/io/plant_set.hpp"
#include "test_util.hpp"

using namespace loopsmith;

namespace {

constexpr double kPi = std::numbers::pi;

// Phi(x), the standard normal CDF.
double Phi(double x) { return 0.5 * std::erfc(-x / std::numbers::sqrt2); }

model::Plant integrator(double K, double tau, double sigma_K) {
  model::Plant p;
  p.name = "K/s";
  p.tf = lti::TransferFunction(lti::Polynomial{K}, lti::Polynomial{1.0, 0.0});  // descending: K / s
  p.delay_s = tau;
  model::PlantUncertainty u;
  u.parameters = {{true, 0}};
  u.covariance = {sigma_K * sigma_K};
  p.uncertainty = u;
  return p;
}

// A covariance on num[0], den[0] and den[d1] (descending) with deviations s and correlations
// rho.
model::PlantUncertainty correlated(const double (&s)[3], const double (&rho)[3][3], std::size_t d1 = 1) {
  model::PlantUncertainty u;
  u.parameters = {{true, 0}, {false, 0}, {false, d1}};
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) u.covariance.push_back(rho[i][k] * s[i] * s[k]);
  return u;
}

}  // namespace

TEST_CASE("uncertainty: the normal quantile") {
  CHECK(analysis::two_sided_z(0.95) == Approx(1.959963984540054).epsilon(1e-13));
  CHECK(analysis::two_sided_z(0.6826894921370859) == Approx(1.0).epsilon(1e-12));
  for (double z : {0.1, 1.0, 2.5, 4.0}) CHECK(analysis::two_sided_z(2.0 * Phi(z) - 1.0) == Approx(z).epsilon(1e-10));
}

TEST_CASE("uncertainty: K e^{-s tau}/s with K uncertain, against its closed forms") {
  const double K = 2.0, tau = 0.1, sK = 0.05 * K;
  analysis::UncertaintyOptions uo;
  uo.samples = 2000;  // a delayed loop's margins take the certified route: about a millisecond each
  uo.seed = 7;
  const auto r = analysis::analyze_uncertainty({integrator(K, tau, sK)}, nullptr, {}, uo);
  const auto& l = r.loops[0];
  REQUIRE(l.uncertain);
  CHECK(l.events.empty());
  const double z = analysis::two_sided_z(0.95), deg = 180.0 / kPi;
  // Nominal.
  CHECK(l.pm_deg.value == Approx(90.0 - K * tau * deg).epsilon(1e-10));
  CHECK(l.gm_db.value == Approx(20.0 * std::log10(kPi / (2.0 * tau * K))).epsilon(1e-10));
  CHECK(l.dm_s.value == Approx(kPi / (2.0 * K) - tau).epsilon(1e-9));
  // First order: the derivatives in K by hand.
  CHECK(l.pm_deg.stddev == Approx(tau * sK * deg).epsilon(1e-6));
  CHECK(l.gm_db.stddev == Approx(20.0 / std::log(10.0) * sK / K).epsilon(1e-6));
  CHECK(l.dm_s.stddev == Approx(kPi / (2.0 * K * K) * sK).epsilon(1e-6));
  // The cloud: each figure monotone in K, so its quantiles are the figure at K's.
  const double K_lo = K - z * sK, K_hi = K + z * sK;
  auto pm = [&](double k) { return 90.0 - k * tau * deg; };
  auto gm = [&](double k) { return 20.0 * std::log10(kPi / (2.0 * tau * k)); };
  auto dm = [&](double k) { return kPi / (2.0 * k) - tau; };
  // The quantile's sampling error with 2,000 samples: some 0.06 of a standard deviation.
  CHECK(std::abs(l.pm_deg.mc_lo - pm(K_hi)) < 0.2 * l.pm_deg.stddev);
  CHECK(std::abs(l.pm_deg.mc_hi - pm(K_lo)) < 0.2 * l.pm_deg.stddev);
  CHECK(std::abs(l.gm_db.mc_lo - gm(K_hi)) < 0.2 * l.gm_db.stddev);
  CHECK(std::abs(l.gm_db.mc_hi - gm(K_lo)) < 0.2 * l.gm_db.stddev);
  CHECK(std::abs(l.dm_s.mc_lo - dm(K_hi)) < 0.2 * l.dm_s.stddev);
  CHECK(std::abs(l.dm_s.mc_hi - dm(K_lo)) < 0.2 * l.dm_s.stddev);
  CHECK(l.pm_deg.compared);
  CHECK(l.pm_deg.agree);
  CHECK(l.gm_db.agree);
  // The same seed gives the same cloud; another seed another.
  const auto again = analysis::analyze_uncertainty({integrator(K, tau, sK)}, nullptr, {}, uo);
  CHECK(again.loops[0].gm_db.mc_lo == l.gm_db.mc_lo);
  uo.seed = 8;
  const auto other = analysis::analyze_uncertainty({integrator(K, tau, sK)}, nullptr, {}, uo);
  CHECK(other.loops[0].gm_db.mc_lo != l.gm_db.mc_lo);
}

TEST_CASE("uncertainty: a cloud that crosses into instability says so, with the normal probability") {
  // Stable while 0 < K tau < pi/2: K = 10, tau = 0.1, sigma 3: P(unstable) = 1 - Phi(1.9027) + Phi(-3.333).
  const double K = 10.0, tau = 0.1, sK = 3.0;
  analysis::UncertaintyOptions uo;
  uo.samples = 4000;
  const auto r = analysis::analyze_uncertainty({integrator(K, tau, sK)}, nullptr, {}, uo);
  const auto& l = r.loops[0];
  const double p = 1.0 - Phi((kPi / (2.0 * tau) - K) / sK) + Phi(-K / sK);
  const double share = static_cast<double>(l.unstable) / static_cast<double>(l.samples);
  CHECK(std::abs(share - p) < 4.0 * std::sqrt(p * (1.0 - p) / 4000.0));
  REQUIRE_FALSE(l.events.empty());
  CHECK_THAT(l.events[0], Catch::Contains("unstable in"));
  CHECK_FALSE(l.gm_db.compared);  // not a smooth interval: the first order is not compared across it
  // The probabilistic check: the GM's lower bound is below 0 dB, and P(GM < 0 dB) is the unstable share.
  analysis::NicholsOptions no;
  const auto nominal = analysis::analyze_nichols({integrator(K, tau, sK)}, nullptr, no);
  analysis::Requirements req;
  req.gm_db = 0.0;
  const auto fails = analysis::check_requirements(r, nominal, req);
  REQUIRE(fails.size() == 1);
  CHECK_THAT(fails[0], Catch::Contains("95 % lower bound"));
  CHECK_THAT(fails[0], Catch::Contains(fmt::format("P(GM < 0 dB) = {:.3g}", share)));
}

TEST_CASE("uncertainty: first order and Monte Carlo agree on Eq. 1's sampled loop with a correlated covariance") {
  const auto set = io::read_plant_set(test::data_path("titan2/elbow_plants.toml"));
  const auto g = io::read_gain_file(test::data_path("../tests/apps/servo-run/inputs/eq1_gains.toml"));
  std::vector<model::Plant> plants = set.plants;
  for (auto& p : plants) {
    const auto num = p.tf.num().descending(), den = p.tf.den().descending();
    const double s[3] = {0.01 * num[0], 0.01 * den[0], 0.02 * den[1]};
    const double rho[3][3] = {{1.0, 0.6, -0.3}, {0.6, 1.0, 0.2}, {-0.3, 0.2, 1.0}};
    p.uncertainty = correlated(s, rho);
  }
  analysis::NicholsOptions no;
  no.sample_rate_hz = 120.0;
  no.discrete = g.joints[0].discrete;
  analysis::UncertaintyOptions uo;
  uo.samples = 4000;
  const auto r = analysis::analyze_uncertainty(plants, &g.joints[0].compensator.tf, no, uo);
  analysis::DriveOptions d;
  d.sample_rate_hz = 120.0;
  d.discrete = g.joints[0].discrete;
  const auto dr = analysis::analyze_drive_uncertainty(plants, g.joints[0].compensator.tf, d, uo);
  for (std::size_t i = 0; i < plants.size(); ++i) {
    INFO(plants[i].name);
    const auto& l = r.loops[i];
    CHECK(l.events.empty());
    for (const auto* f : {&l.gm_db, &l.pm_deg, &l.dm_s, &l.ms_db, &dr.plants[i].peak_counts}) {
      CHECK(f->compared);
      CHECK(f->agree);
      CHECK(f->stddev > 0.0);
      CHECK(f->first_lo < f->value);
      CHECK(f->value < f->first_hi);
    }
  }
}

TEST_CASE("plant set: the covariance read exactly, hand-written deviations as independent, a fit without covariance refused") {
  const std::string head = "[[plant]]\nname = \"p\"\nnum = [0.0005]\nden = [0.00075, 0.019, 1.0, 0.0]\n";
  const auto ok = io::parse_plant_set(head + "[plant.covariance]\nparameters = [\"num[0]\", \"den[1]\"]\n"
                                             "matrix = [[4e-14, 1e-13], [1e-13, 1e-9]]\n",
                                      "p.toml");
  REQUIRE(ok.plants[0].uncertainty);
  const auto& u = *ok.plants[0].uncertainty;
  CHECK(u.name(0) == "num[0]");
  CHECK(u.name(1) == "den[1]");
  CHECK(u.covariance[1] == 1e-13);
  CHECK_FALSE(u.independent);
  const auto sd = io::parse_plant_set(head + "[plant.stddev]\nnum = [1e-6]\nden = [0, 2e-4, 0, 0]\n", "p.toml");
  REQUIRE(sd.plants[0].uncertainty);
  CHECK(sd.plants[0].uncertainty->independent);
  CHECK(sd.plants[0].uncertainty->parameters.size() == 2);  // the zeros are fixed coefficients
  CHECK(sd.plants[0].uncertainty->covariance[3] == Approx(4e-8));
  const auto fit = io::parse_plant_set(head + "[plant.fit]\nsource = \"x.csv\"\n[plant.stddev]\nnum = [1e-6]\n", "p.toml");
  CHECK_FALSE(fit.plants[0].uncertainty);
  CHECK_THAT(fit.plants[0].uncertainty_refused, Catch::Contains("refit it for the covariance"));
  for (const auto& [tail, what] : std::vector<std::pair<std::string, std::string>>{
           {"parameters = [\"num[1]\"]\nmatrix = [[1.0]]", "not a coefficient of this plant"},
           {"parameters = [\"b0\"]\nmatrix = [[1.0]]", "not a coefficient"},
           {"parameters = [\"num[0]\", \"num[0]\"]\nmatrix = [[1.0, 0.0], [0.0, 1.0]]", "named twice"},
           {"parameters = [\"num[0]\", \"den[0]\"]\nmatrix = [[1.0, 0.5], [0.4, 1.0]]", "not symmetric"},
           {"parameters = [\"num[0]\", \"den[0]\"]\nmatrix = [[1.0, 2.0], [2.0, 1.0]]", "not a covariance"},
           {"parameters = [\"num[0]\"]\nmatrix = [[1.0, 0.0]]", "holds 1 numbers"},
           {"parameters = [\"num[0]\"]\nmatrix = [[1.0]]\nscale = 2", "scale"},
       }) {
    INFO(tail);
    try {
      io::parse_plant_set(head + "[plant.covariance]\n" + tail + "\n", "p.toml");
      FAIL("accepted");
    } catch (const InputError& e) {
      CHECK_THAT(e.what(), Catch::Contains(what));
    }
  }
}

TEST_CASE("uncertainty: a relay's cycle on K e^{-s tau}/s, its amplitude 8 M K tau / pi^2 linear in K") {
  // The ideal relay's N = 4M/(pi A) is real: the cycle sits where L's phase is -180 deg,
  // w = pi/(2 tau), with A = 4M |L(jw)| / pi = 8 M K tau / pi^2.
  const double K = 2.0, tau = 0.1, sK = 0.1, M = 1.5;
  const std::vector<model::Plant> plants{integrator(K, tau, sK)};
  model::Compensator unit;
  unit.tf = lti::TransferFunction(lti::Polynomial{1.0}, lti::Polynomial{1.0});
  const std::vector<analysis::ElementCase> elements{{std::shared_ptr<const model::Nonlinearity>(model::make_relay(M)), 0.0}};
  analysis::LimitCycleAnalysisOptions ao;
  ao.search.w_max_rad_s = 50.0;  // the first phase crossing (15.7 rad/s) and not the delay's later ones
  const auto a = analysis::analyze_limit_cycles(plants, unit, elements, ao);
  REQUIRE(!a.cases[0].result.cycles.empty());
  analysis::UncertaintyOptions uo;
  uo.samples = 4000;
  const auto r = analysis::analyze_cycle_uncertainty(plants, unit, ao, a, uo);
  // The cycle of largest amplitude is the first phase crossing's.
  const analysis::CycleUncertainty* first = nullptr;
  for (const auto& c : r.cycles)
    if (!first || c.amplitude_rad.value > first->amplitude_rad.value) first = &c;
  REQUIRE(first);
  const double k = 8.0 * M * tau / (kPi * kPi);
  CHECK(first->amplitude_rad.value == Approx(k * K).epsilon(1e-9));
  CHECK(first->amplitude_rad.stddev == Approx(k * sK).epsilon(1e-6));
  const double z = analysis::two_sided_z(0.95);
  CHECK(std::abs(first->amplitude_rad.mc_lo - k * (K - z * sK)) < 0.15 * k * sK);  // 4,000 samples: 0.04 sigma of noise
  CHECK(std::abs(first->amplitude_rad.mc_hi - k * (K + z * sK)) < 0.15 * k * sK);
  CHECK(first->events.empty());
  CHECK(first->amplitude_rad.agree);
  // The check holds for the upper bound, with the probability by the normal CDF.
  const double limit = k * K;  // at the estimate: about half the cloud is over it
  const auto fails = analysis::check_limit_cycles(r, a, limit);
  bool found = false;
  for (const auto& f : fails) found = found || f.find("P(A > ") != std::string::npos;
  CHECK(found);
}

TEST_CASE("uncertainty: the fast route's cloud is the factored route's, sample by sample, events and all") {
  // Continuous loops: Eq. 1 and a lead without an integral, on Table 1's plants, a type-0 plant and
  // a plant with a lightly damped mode, with a correlated covariance of 3 % and of 15 % (wide enough
  // for unstable samples and crossings that appear): every sample's GM, PM and Ms by
  // lti::polynomial_margins equal lti::margins'.
  const auto set = io::read_plant_set(test::data_path("titan2/elbow_plants.toml"));
  std::vector<model::Plant> base = set.plants;
  model::Plant type0 = base[0], resonant = base[0];
  type0.name = "type 0";
  type0.tf = lti::TransferFunction(lti::Polynomial{0.0005311}, lti::Polynomial{0.0007501, 0.01935, 1.0, 0.05});
  resonant.name = "resonant";
  resonant.tf = lti::TransferFunction(lti::Polynomial{0.0005311},
                                      lti::Polynomial{0.0007501, 0.01935, 1.0, 0.0} * lti::Polynomial{1.0 / 400.0, 0.002, 1.0});
  base.push_back(type0);
  base.push_back(resonant);
  const double z[] = {0.2}, pl[] = {0.06, 15.0};
  const auto eq1 = lti::TransferFunction::from_compensator_form(10000.0, z, pl, 100.0);
  const lti::TransferFunction lead(lti::Polynomial{300.0, 6000.0}, lti::Polynomial{0.01, 1.0});
  long unstable = 0, stable = 0, events = 0;  // events: those of crossovers
  for (const double spread : {0.03, 0.15}) {
    std::vector<model::Plant> plants = base;
    for (auto& p : plants) {
      const auto num = p.tf.num().descending(), den = p.tf.den().descending();
      const std::size_t d1 = den.size() - 3;  // the s^2 coefficient's index (descending)
      const double s[3] = {spread * num[0], spread * den[0], spread * den[d1]};
      const double rho[3][3] = {{1.0, 0.5, -0.2}, {0.5, 1.0, 0.3}, {-0.2, 0.3, 1.0}};
      p.uncertainty = correlated(s, rho, d1);
    }
    for (const auto* comp : {&eq1, &lead}) {
      analysis::UncertaintyOptions fast, full;
      fast.samples = full.samples = 2000;
      full.fast_route = false;
      const auto a = analysis::analyze_uncertainty(plants, comp, {}, fast);
      const auto b = analysis::analyze_uncertainty(plants, comp, {}, full);
      for (std::size_t i = 0; i < plants.size(); ++i) {
        INFO(plants[i].name << ", spread " << spread);
        const auto &la = a.loops[i], &lb = b.loops[i];
        CHECK(la.unstable == lb.unstable);
        CHECK(la.failed == lb.failed);
        CHECK(la.crossings_changed == lb.crossings_changed);
        CHECK(la.events == lb.events);
        unstable += la.unstable;
        stable += la.samples - la.unstable;
        for (const auto& e : la.events) events += e.find("crossover") != std::string::npos;
        REQUIRE(la.gm_cloud.size() == lb.gm_cloud.size());
        int differ = 0;
        for (std::size_t k = 0; k < la.gm_cloud.size(); ++k) {
          auto same = [](double x, double y) { return x == y || std::abs(x - y) <= 1e-6; };
          differ += !same(la.gm_cloud[k], lb.gm_cloud[k]) || !same(la.pm_cloud[k], lb.pm_cloud[k]) ||
                    !same(la.ms_cloud[k], lb.ms_cloud[k]);
        }
        CHECK(differ == 0);
      }
    }
  }
  // Both kinds of sample in number, and crossings appearing and disappearing.
  CHECK(unstable > 1000);
  CHECK(stable > 10000);
  CHECK(events >= 3);
}

TEST_CASE("uncertainty: QFT templates from the cloud hold the true plant as the chi-square law says") {
  // Plant 1 with a correlated 1 % covariance on three coefficients (a nearly linear map to the
  // template plane). The 50 % region is the ellipsoid |x|^2 <= chi2_3(0.5) = 2.366; its image's
  // hull at a frequency holds a true plant drawn from the same law with the probability that a
  // 2-D normal lies within that radius: 1 - exp(-2.366 / 2) = 0.694 (the projection of the
  // ellipsoid), not 0.5: a closed form the hull must meet.
  const auto set = io::read_plant_set(test::data_path("titan2/elbow_plants.toml"));
  model::Plant p = set.plants[0];
  const auto num = p.tf.num().descending(), den = p.tf.den().descending();
  const double s[3] = {0.01 * num[0], 0.01 * den[0], 0.01 * den[1]};
  const double rho[3][3] = {{1.0, 0.5, -0.2}, {0.5, 1.0, 0.3}, {-0.2, 0.3, 1.0}};
  p.uncertainty = correlated(s, rho);
  analysis::QftOptions qo;
  qo.w_design_rad_s = {1.0, 10.0, 30.0};
  analysis::UncertaintyOptions uo;
  uo.confidence = 0.5;
  uo.samples = 20000;
  const auto cloud = analysis::qft_cloud({p}, qo, uo);
  CHECK(std::abs(static_cast<double>(cloud.region.size()) - 10000.0) <= 1.0);
  // True plants from another stream of the same law (Cholesky of the covariance, by hand).
  const double C[3][3] = {{s[0] * s[0], rho[0][1] * s[0] * s[1], rho[0][2] * s[0] * s[2]},
                          {rho[1][0] * s[1] * s[0], s[1] * s[1], rho[1][2] * s[1] * s[2]},
                          {rho[2][0] * s[2] * s[0], rho[2][1] * s[2] * s[1], s[2] * s[2]}};
  double L[3][3] = {};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j <= i; ++j) {
      double v = C[i][j];
      for (int k = 0; k < j; ++k) v -= L[i][k] * L[j][k];
      L[i][j] = i == j ? std::sqrt(v) : v / L[j][j];
    }
  std::mt19937_64 rng(99);
  std::normal_distribution<double> nd;
  const int trials = 3000;
  for (std::size_t k = 0; k < qo.w_design_rad_s.size(); ++k) {
    const double w = qo.w_design_rad_s[k];
    auto point = [&](const lti::TransferFunction& tf) {
      const auto r = tf.at(w) / p.tf.at(w);
      return std::pair<double, double>{std::arg(r) * 180.0 / kPi, 20.0 * std::log10(std::abs(r))};
    };
    std::vector<std::pair<double, double>> hull;
    for (std::size_t i : cloud.hull[k]) hull.push_back(point(cloud.region[i].tf));
    REQUIRE(hull.size() >= 3);
    int inside = 0;
    for (int t = 0; t < trials; ++t) {
      const double x[3] = {nd(rng), nd(rng), nd(rng)};
      double d[3] = {};
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j <= i; ++j) d[i] += L[i][j] * x[j];
      const lti::TransferFunction truth(lti::Polynomial{num[0] + d[0]},
                                        lti::Polynomial{den[0] + d[1], den[1] + d[2], den[2], den[3]});
      const auto q = point(truth);
      bool in = true;  // counterclockwise hull: left of every edge
      for (std::size_t e = 0; e < hull.size() && in; ++e) {
        const auto& a = hull[e];
        const auto& b = hull[(e + 1) % hull.size()];
        in = (b.first - a.first) * (q.second - a.second) - (b.second - a.second) * (q.first - a.first) >= 0.0;
      }
      inside += in;
    }
    const double share = static_cast<double>(inside) / trials;
    INFO("w " << w << ": " << share << " of true plants inside the 50 % region's hull");
    CHECK(std::abs(share - (1.0 - std::exp(-2.366 / 2.0))) < 4.0 * std::sqrt(0.694 * 0.306 / trials) + 0.01);
  }
  // The QFT check on the set and the region: never milder than on the plant alone.
  qo.delta_db = 6.0;
  const double z[] = {0.2}, pl[] = {0.06, 15.0};
  const auto eq1 = lti::TransferFunction::from_compensator_form(10000.0, z, pl, 100.0);
  const auto alone = analysis::analyze_qft({p}, eq1, qo);
  const auto with = analysis::analyze_qft({p}, eq1, qo, &cloud);
  REQUIRE(alone.checks.size() == with.checks.size());
  for (std::size_t i = 0; i < alone.checks.size(); ++i) CHECK(with.checks[i].value_db >= alone.checks[i].value_db);
  CHECK(with.cloud_region == cloud.region.size());
}

TEST_CASE("uncertainty: the first order alone is the full analysis' first order, without a cloud") {
  const double K = 2.0, tau = 0.1, sK = 0.05 * K;
  analysis::UncertaintyOptions full, first;
  full.samples = 200;
  first.first_order_only = true;
  const auto a = analysis::analyze_uncertainty({integrator(K, tau, sK)}, nullptr, {}, full);
  const auto b = analysis::analyze_uncertainty({integrator(K, tau, sK)}, nullptr, {}, first);
  const auto &la = a.loops[0], &lb = b.loops[0];
  CHECK(lb.samples == 0);
  CHECK(lb.gm_cloud.empty());
  for (auto [fa, fb] : {std::pair{&la.gm_db, &lb.gm_db}, std::pair{&la.pm_deg, &lb.pm_deg}, std::pair{&la.ms_db, &lb.ms_db}}) {
    CHECK(fb->first_lo == fa->first_lo);
    CHECK(fb->first_hi == fa->first_hi);
    CHECK(fb->mc_lo == fb->first_lo);
    CHECK(fb->mc_hi == fb->first_hi);
    CHECK_FALSE(fb->compared);
  }
}
