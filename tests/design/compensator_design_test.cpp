// design-comp's discrete form never makes the loop that runs worse than Tustin's plain map; with
// --confidence its design meets the specs with the stated probability on plants drawn afresh.
#include "loopsmith/design/compensator_design.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <random>

#include "loopsmith/analysis/drive.hpp"
#include "loopsmith/analysis/nichols.hpp"
#include "loopsmith/analysis/uncertainty.hpp"
#include "loopsmith/io/plant_set.hpp"
#include "loopsmith/model/compensator.hpp"
#include "loopsmith/model/plant.hpp"
#include "test_util.hpp"

using namespace loopsmith;

namespace {

// The lead 2 (s/20 + 1)/(s/200 + 1), no integral, on a DC motor 50/(s (0.02 s + 1)): the case
// where the fit map once put a pole at z = -0.9989 (|C| 958 at Nyquist against 20) and a drive
// peak of 1096 counts against Tustin's 25.7, while the report said "meets specs".
model::Compensator lead() {
  model::Compensator c;
  c.name = "lead";
  c.gain = 2.0;
  c.zeros_rad_s = {20.0};
  c.poles_rad_s = {200.0};
  c.tf = lti::TransferFunction::from_compensator_form(c.gain, c.zeros_rad_s, c.poles_rad_s, 0.0);
  return c;
}

std::vector<model::Plant> dc_motor() {
  model::Plant p;
  p.name = "motor";
  p.tf = lti::TransferFunction(lti::Polynomial{50.0}, lti::Polynomial{0.02, 1.0, 0.0});
  return {p};
}

}  // namespace

TEST_CASE("design: every map's running loop is at least as good as Tustin's, at 200, 500 and 1000 Hz") {
  const auto c = lead();
  for (double rate : {200.0, 500.0, 1000.0})
    for (auto method : {model::Discretization::kFit, model::Discretization::kMatched, model::Discretization::kZoh}) {
      design::CompensatorDesignOptions o;
      o.specs.stiffness_counts_per_rad = 1.0;
      o.specs.sample_rate_hz = rate;
      o.discretize.method = method;
      const auto d = design::design_compensator(dc_motor(), o, &c, nullptr);
      design::CompensatorDesignOptions t = o;
      t.discretize.method = model::Discretization::kTustin;
      const auto ref = design::design_compensator(dc_motor(), t, &c, nullptr);
      INFO(rate << " Hz, " << model::to_string(method) << ": " << d.discretization_fallback);
      REQUIRE(d.running);
      CHECK(d.running->max_drive_counts <= ref.running->max_drive_counts * (1.0 + 1e-4) + 0.05);
      CHECK(d.running->worst_gm_db >= ref.running->worst_gm_db - 5e-4);
      CHECK(d.running->worst_pm_deg >= ref.running->worst_pm_deg - 5e-4);
      CHECK(d.running->worst_ms_db <= ref.running->worst_ms_db + 5e-4);
      // A fallback says so and runs Tustin's sections.
      if (!d.discretization_fallback.empty()) CHECK(d.discrete->method == model::Discretization::kTustin);
      else CHECK(d.discrete->method == method);
      // Judged to Nyquist, not to a fifth of it: the sections that run never rise more than 1 dB
      // above the continuous lead anywhere below Nyquist (measured here on a grid of its own;
      // the fit's pole at z = -0.9989 once gave |C| 958 at Nyquist against 20).
      const double nyq = std::numbers::pi * rate;
      double excess = -1e9;
      for (int k = 0; k <= 4000; ++k) {
        const double w = 1e-2 * std::pow(nyq / 1e-2, k / 4000.0);
        excess = std::max(excess, 20.0 * std::log10(std::abs(d.discrete->at(w)) / std::abs(c.tf.at(w))));
      }
      CHECK(excess < 1.0);
      CHECK(d.discretization_error_nyquist.max_gain_excess_db == Approx(std::max(excess, 0.0)).margin(0.05));
    }
}

TEST_CASE("design --confidence: the synthesized compensator meets its specs with the stated probability") {
  // Table 1's plants, each coefficient known to 2 % (independent). Designed on the plants alone,
  // the synthesis puts the binding GM at the spec: on the clouds its 95 % lower bound falls short,
  // and so do fresh plants. Designed with confidence 0.95 (the plants and their regions' axis
  // plants), the probabilistic checks hold, and fresh plants drawn from the same law by the test
  // itself, judged at 120 Hz with the sections the gain file would hold, fail GM, PM or the drive
  // bound each in at most 2.5 % of the draws (the lower tail of a two-sided 95 % interval), to
  // binomial scatter.
  const auto set = io::read_plant_set(test::data_path("titan2/elbow_plants.toml"));
  std::vector<model::Plant> plants = set.plants;
  for (auto& p : plants) {
    const auto num = p.tf.num().descending(), den = p.tf.den().descending();
    const double s[3] = {0.02 * num[0], 0.02 * den[0], 0.02 * den[1]};
    model::PlantUncertainty u;
    u.parameters = {{true, 0}, {false, 0}, {false, 1}};
    u.covariance = {s[0] * s[0], 0.0, 0.0, 0.0, s[1] * s[1], 0.0, 0.0, 0.0, s[2] * s[2]};
    p.uncertainty = u;
  }
  design::CompensatorDesignOptions o;
  o.specs.sample_rate_hz = 120.0;
  o.synthesis.global_evaluations = 2000;
  o.synthesis.local_evaluations = 600;
  analysis::UncertaintyOptions uo;
  uo.samples = 2000;
  const int draws = 2000;
  const double bound = 0.025 + 3.0 * std::sqrt(0.025 * 0.975 / draws);
  // The largest share of fresh draws failing one spec, over the plants and the three specs.
  auto worst_fresh_share = [&](const design::CompensatorDesign& d) {
    std::mt19937_64 rng(2024);
    std::normal_distribution<double> nd;
    double worst = 0.0;
    for (const auto& p : set.plants) {
      const auto num = p.tf.num().descending(), den = p.tf.den().descending();
      std::vector<model::Plant> fresh;
      for (int k = 0; k < draws; ++k) {
        model::Plant q = p;
        q.tf = lti::TransferFunction(lti::Polynomial{num[0] * (1.0 + 0.02 * nd(rng))},
                                     lti::Polynomial{den[0] * (1.0 + 0.02 * nd(rng)), den[1] * (1.0 + 0.02 * nd(rng)), den[2], den[3]});
        fresh.push_back(q);
      }
      analysis::NicholsOptions no;
      no.sample_rate_hz = 120.0;
      no.discrete = d.discrete;
      const auto m = analysis::analyze_nichols(fresh, &d.design.tf, no);
      analysis::DriveOptions dr;
      dr.sample_rate_hz = 120.0;
      dr.discrete = d.discrete;
      const auto drive = analysis::analyze_drive(fresh, d.design.tf, dr);
      int gm = 0, pm = 0, peak = 0;
      for (std::size_t k = 0; k < fresh.size(); ++k) {
        const auto& mk = m.loops[k].margins;
        gm += !mk.closed_loop_stable || mk.gain_margin_db < o.specs.gm_min_db;
        pm += !mk.closed_loop_stable || mk.phase_margin_deg < o.specs.pm_min_deg;
        peak += !(drive.plants[k].peak_counts <= o.specs.drive_limit_counts);
      }
      UNSCOPED_INFO(p.name << ": GM fails " << gm << ", PM " << pm << ", drive " << peak << " of " << draws);
      worst = std::max({worst, gm / double(draws), pm / double(draws), peak / double(draws)});
    }
    return worst;
  };
  // Plain: the bound falls short, and fresh plants fail more often than the confidence allows.
  {
    const auto d = design::design_compensator(plants, o, nullptr, nullptr);
    REQUIRE(d.pass());
    analysis::NicholsOptions no;
    no.sample_rate_hz = 120.0;
    no.discrete = d.discrete;
    const auto r = analysis::analyze_uncertainty(plants, &d.design.tf, no, uo);
    analysis::Requirements req;
    req.gm_db = o.specs.gm_min_db;
    req.pm_deg = o.specs.pm_min_deg;
    CHECK_FALSE(analysis::check_requirements(r, analysis::analyze_nichols(plants, &d.design.tf, no), req).empty());
    CHECK(worst_fresh_share(d) > bound);
  }
  o.confidence = uo;
  const auto d = design::design_compensator(plants, o, nullptr, nullptr);
  CHECK(d.region_plants == 24);
  INFO((d.confidence_failures.empty() ? std::string() : d.confidence_failures.front()));
  REQUIRE(d.pass());
  REQUIRE(d.discrete);
  CHECK(worst_fresh_share(d) <= bound);
}
