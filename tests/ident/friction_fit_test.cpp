// Friction from the logs (fit-plant --friction): logs made by the rig simulation with known
// stick-slip friction through the compliance (RigOptions::coulomb_deflection_rad,
// stiction_ratio), from Table 1 plants at 120 Hz with the resolver's 12-bit quantization, noise
// and valve bias, fitted back with the element in the model. The rig's element follows the path
// by 32 substeps and parabolas, the fit's by 4 substeps and cubics: two integrations of the
// same physics. The truth is the rig's, not the fit's: K, wn and zeta of the Table 1 plant by
// hand, d and r as given to the rig.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <numbers>
#include <tuple>

#include "ident/friction_bootstrap.hpp"
#include "ident/friction_detail.hpp"
#include "loopsmith/ident/excitation.hpp"
#include "loopsmith/ident/fit.hpp"
#include "loopsmith/ident/frf.hpp"
#include "loopsmith/ident/rig_sim.hpp"
#include "loopsmith/io/log_csv.hpp"
#include "loopsmith/io/plant_set.hpp"
#include "plant_truth.hpp"
#include "rig_log_table.hpp"
#include "test_util.hpp"

using namespace loopsmith;

namespace {

using Truth = test::PlantTruth;
constexpr auto truth_of = test::plant_truth;

// A stepped sine scheduled for `amplitude` rad on `nominal` (the model an engineer has before
// the test), open loop, through `plant` with friction.
model::Signals friction_log(const lti::TransferFunction& plant, const lti::TransferFunction& nominal, double d, double r,
                            double amplitude, std::uint64_t seed) {
  ident::RigOptions rig;
  rig.bias_counts = 12.5;
  rig.resolver_count_rad = 2.0 * std::numbers::pi / 4096.0;
  rig.noise_rad = 2e-4;
  rig.seed = seed;
  rig.coulomb_deflection_rad = d;
  rig.stiction_ratio = r;
  ident::SteppedSineOptions o;
  o.target_amplitude_rad = amplitude;
  const auto e = ident::stepped_sine(o, &nominal).u;
  return io::load_signals(test::rig_log_table(ident::simulate_rig(plant, e, rig)), {});
}

model::PlantFit linear_fit(const model::Signals& s, ident::FitOptions& o) {
  o.sample_rate_hz = 1.0 / s.sample_time_s;
  return ident::fit_time_domain(s, ident::fit_frequency_response(ident::analyze_stepped_sine(s), o), o);
}

}  // namespace

TEST_CASE("fit-plant --friction recovers d and r within 10 % and the plant within 1 %", "[ident][friction]") {
  // Every Table 1 plant, d from 0.5 to 5 mrad and r from 1.2 to 4 (the corners and between),
  // each log swept at ten times the breakaway deflection (1 + r) d at the joint (20 to 250
  // mrad), as an engineer sweeps a sticky joint.
  const auto set = io::read_plant_set(test::data_path("titan2/elbow_plants.toml"));
  std::uint64_t seed = 40;
  struct Case {
    std::size_t plant;
    double d, r;
  };
  double worst_d = 0.0, worst_r = 0.0, worst_plant = 0.0;
  for (const Case c : {Case{0, 0.5e-3, 1.2}, Case{1, 2e-3, 2.5}, Case{2, 5e-3, 2.0}, Case{3, 1e-3, 4.0}, Case{0, 2e-3, 1.5},
                       Case{0, 5e-3, 4.0}, Case{1, 0.5e-3, 4.0}, Case{3, 5e-3, 1.2}, Case{2, 0.5e-3, 1.2}, Case{1, 3e-3, 3.0},
                       Case{3, 0.8e-3, 2.0}, Case{2, 1.5e-3, 3.5}}) {
    const auto& plant = set.plants[c.plant];
    const Truth truth = truth_of(plant.tf);
    const auto s = friction_log(plant.tf, set.plants[0].tf, c.d, c.r, std::clamp(10.0 * (1.0 + c.r) * c.d, 0.02, 0.25), ++seed);
    ident::FitOptions o;
    const auto t = linear_fit(s, o);
    o.friction = true;
    const auto ff = ident::fit_time_domain_friction({&s}, t, o);
    REQUIRE(ff.friction);
    const auto& f = *ff.friction;
    INFO(fmt::format("{} d {:.4g} r {:.3g}: linear K {:.6g} wn {:.5g} zeta {:.4g}; friction K {:.6g} ({:.6g}) wn {:.5g} ({:.5g}) "
                     "zeta {:.4g} ({:.4g}) d {:.4g} +- {:.2g} r {:.4g} +- {:.2g}; {}",
                     plant.name, c.d, c.r, t.velocity_gain, t.wn_rad_s, t.zeta, ff.velocity_gain, truth.K, ff.wn_rad_s,
                     truth.wn, ff.zeta, truth.zeta, f.coulomb_deflection_rad, f.coulomb_deflection_stddev, f.stiction_ratio,
                     f.stiction_ratio_stddev, ff.message));
    CHECK(ff.converged);
    CHECK(test::close(f.coulomb_deflection_rad, c.d, 0.10));
    CHECK(test::close(f.stiction_ratio, c.r, 0.10));
    CHECK(test::close(ff.velocity_gain, truth.K, 0.01));
    CHECK(test::close(ff.wn_rad_s, truth.wn, 0.01));
    CHECK(test::close(ff.zeta, truth.zeta, 0.01));
    CHECK(f.coulomb_deflection_stddev > 0.0);
    CHECK(f.stiction_ratio_stddev > 0.0);
    worst_d = std::max(worst_d, std::abs(f.coulomb_deflection_rad / c.d - 1.0));
    worst_r = std::max(worst_r, std::abs(f.stiction_ratio / c.r - 1.0));
    worst_plant = std::max({worst_plant, std::abs(ff.velocity_gain / truth.K - 1.0), std::abs(ff.wn_rad_s / truth.wn - 1.0),
                            std::abs(ff.zeta / truth.zeta - 1.0)});
  }
  WARN(fmt::format("worst over the 12 logs: d {:.2f} %, r {:.2f} %, K/wn/zeta {:.2f} %", 100 * worst_d, 100 * worst_r,
                   100 * worst_plant));
}

TEST_CASE("fit-plant --friction: two levels of one joint fitted together", "[ident][friction]") {
  // Plant 1 at d = 1.5 mrad, r = 3, swept at 40 and 120 mrad: one friction for both logs.
  const auto set = io::read_plant_set(test::data_path("titan2/elbow_plants.toml"));
  const auto& plant = set.plants[0];
  const auto low = friction_log(plant.tf, plant.tf, 1.5e-3, 3.0, 0.04, 7);
  const auto high = friction_log(plant.tf, plant.tf, 1.5e-3, 3.0, 0.12, 8);
  ident::FitOptions o;
  const auto t = linear_fit(low, o);
  o.friction = true;
  const auto ff = ident::fit_time_domain_friction({&low, &high}, t, o);
  REQUIRE(ff.friction);
  CHECK(ff.converged);
  CHECK(ff.points == static_cast<int>(low.y.size() + high.y.size()));
  CHECK(test::close(ff.friction->coulomb_deflection_rad, 1.5e-3, 0.10));
  CHECK(test::close(ff.friction->stiction_ratio, 3.0, 0.10));
  const Truth truth = truth_of(plant.tf);
  CHECK(test::close(ff.wn_rad_s, truth.wn, 0.01));
  CHECK(test::close(ff.zeta, truth.zeta, 0.01));
}

TEST_CASE("fit-plant --friction: the smooth model's analytic Jacobian against central differences", "[ident][friction]") {
  // Every column (the plant's coefficients, the bias, y0, ln d, ln b) at a point off the fit's
  // path, on a log with some 1,500 breakaways: the chain rule through the walk and the
  // breakaways' times against differences of whole simulations (steps 1e-6 of each parameter).
  const auto set = io::read_plant_set(test::data_path("titan2/elbow_plants.toml"));
  const auto s = friction_log(set.plants[1].tf, set.plants[0].tf, 2e-3, 2.5, 0.07, 3);
  const ident::ModelStructure m;
  const auto& tf = set.plants[1].tf;
  // theta = [K, a, b] of K / (a s^3 + b s^2 + s), 2 % off plant 2; bias, y0; ln d, ln b.
  std::vector<double> q{1.02 * tf.num()[0] / tf.den()[1], 0.98 * tf.den()[3] / tf.den()[1], 1.02 * tf.den()[2] / tf.den()[1],
                        10.0, 1e-4, std::log(1.8e-3), std::log(3.4 * 1.8e-3)};
  std::vector<double> r, J, rp, rm;
  REQUIRE(ident::friction_detail::smooth_model({&s}, m, q, r, &J));
  for (std::size_t j = 0; j < q.size(); ++j) {
    std::vector<double> x = q;
    const double h = 1e-6 * std::max(std::abs(q[j]), j == 3 ? 1.0 : 1e-300);
    x[j] = q[j] + h;
    REQUIRE(ident::friction_detail::smooth_model({&s}, m, x, rp, nullptr));
    x[j] = q[j] - h;
    REQUIRE(ident::friction_detail::smooth_model({&s}, m, x, rm, nullptr));
    double diff = 0.0, norm = 0.0;
    for (std::size_t k = 0; k < r.size(); ++k) {
      const double fd = (rp[k] - rm[k]) / (2.0 * h), an = J[k * q.size() + j];
      diff += (fd - an) * (fd - an);
      norm += fd * fd;
    }
    INFO("column " << j << ": |central - analytic| / |central| = " << std::sqrt(diff / norm));
    CHECK(norm > 0.0);
    CHECK(std::sqrt(diff / norm) < 2e-4);
  }
}

TEST_CASE("fit-plant --friction writes no friction for a log that shows none", "[ident][friction]") {
  // A frictionless joint (plant 2 through the same rig, no element): the stick-slip model fits no
  // better than the linear one beyond chance, so no friction is claimed and the linear fit stands.
  const auto set = io::read_plant_set(test::data_path("titan2/elbow_plants.toml"));
  const auto s = friction_log(set.plants[1].tf, set.plants[0].tf, 0.0, 1.0, 0.05, 9);  // d = 0: no element
  ident::FitOptions o;
  const auto t = linear_fit(s, o);
  o.friction = true;
  const auto ff = ident::fit_time_domain_friction({&s}, t, o);
  INFO(ff.friction_note);
  CHECK_FALSE(ff.friction);
  CHECK(ff.friction_note.find("the log shows no friction") != std::string::npos);
  CHECK(ff.theta == t.theta);
}

TEST_CASE("fit-plant --friction --bootstrap: the standard deviations are the estimates' scatter over logs of one joint",
          "[ident][friction]") {
  // The reference is the thing itself: sixteen logs of one joint (plant 1, d = 3 mrad, r = 4, the
  // rig's noise and 12-bit counts, each log its own noise seed), each fitted; the scatter of
  // their estimates is what a standard deviation claims. Measured: the curvature's deviation of d
  // (s^2 (J^T J)^-1 scaled by the residuals' correlation time) is a quarter of that scatter (the
  // sampled model's cost is rough: friction_fit.cpp); the bootstrap's, from the first log's fit
  // and 24 refits, is 0.8 to 1.1 of it for d, r, K, wn and zeta. The check: within a factor of 2
  // either way (two spreads of 16 and 24 draws differ by up to 1.6 at 95 %), the curvature's d
  // under a third.
  const auto set = io::read_plant_set(test::data_path("titan2/elbow_plants.toml"));
  const auto& plant = set.plants[0];
  ident::RigOptions rig;
  rig.bias_counts = 12.5;
  rig.resolver_count_rad = 2.0 * std::numbers::pi / 4096.0;
  rig.noise_rad = 2e-4;
  rig.coulomb_deflection_rad = 3e-3;
  rig.stiction_ratio = 4.0;
  ident::SteppedSineOptions so;
  so.target_amplitude_rad = 0.1;
  const auto e = ident::stepped_sine(so, &plant.tf).u;
  ident::PlantFitJob job;
  job.fit.friction = true;
  std::vector<double> d, r, K, wn, zeta;
  model::LogTable first;
  for (std::uint64_t seed = 1; seed <= 16; ++seed) {
    rig.seed = seed;
    const auto table = test::rig_log_table(ident::simulate_rig(plant.tf, e, rig));
    if (seed == 1) first = table;
    const auto p = ident::fit_plant_logs({&table}, "joint", job);
    REQUIRE(p.fit.friction);
    d.push_back(p.fit.friction->coulomb_deflection_rad);
    r.push_back(p.fit.friction->stiction_ratio);
    K.push_back(p.fit.velocity_gain);
    wn.push_back(p.fit.wn_rad_s);
    zeta.push_back(p.fit.zeta);
  }
  const auto scatter = [](const std::vector<double>& v) {
    double m = 0.0, s = 0.0;
    for (const double x : v) m += x / static_cast<double>(v.size());
    for (const double x : v) s += (x - m) * (x - m);
    return std::sqrt(s / static_cast<double>(v.size() - 1));
  };
  job.friction_bootstrap = 24;
  const auto p = ident::fit_plant_logs({&first}, "joint", job);
  REQUIRE(p.fit.bootstrap);
  const auto& b = *p.fit.bootstrap;
  const auto& f = *p.fit.friction;
  INFO(fmt::format("scatter over 16 logs: d {:.3g}, r {:.3g}, K {:.3g}, wn {:.3g}, zeta {:.3g}; the bootstrap's: d {:.3g}, r "
                   "{:.3g}, K {:.3g}, wn {:.3g}, zeta {:.3g} (noise {:.3g} mrad); the curvature's: d {:.3g}, r {:.3g}",
                   scatter(d), scatter(r), scatter(K), scatter(wn), scatter(zeta), f.coulomb_deflection_stddev,
                   f.stiction_ratio_stddev, p.fit.velocity_gain_stddev, p.fit.wn_stddev, p.fit.zeta_stddev, b.noise_rad * 1e3,
                   b.coulomb_deflection_curvature_stddev, b.stiction_ratio_curvature_stddev));
  CHECK(b.replicates == 24);
  CHECK(b.count_rad == Approx(rig.resolver_count_rad).epsilon(1e-6));
  // The noise the refits were made with: the rig's, from the residuals less the quantizer's share.
  CHECK(b.noise_rad == Approx(rig.noise_rad).epsilon(0.25));
  for (const auto& [name, stated, actual] :
       {std::tuple{"d", f.coulomb_deflection_stddev, scatter(d)}, std::tuple{"r", f.stiction_ratio_stddev, scatter(r)},
        std::tuple{"K", p.fit.velocity_gain_stddev, scatter(K)}, std::tuple{"wn", p.fit.wn_stddev, scatter(wn)},
        std::tuple{"zeta", p.fit.zeta_stddev, scatter(zeta)}}) {
    INFO(name << ": the bootstrap's " << stated << " against the scatter " << actual);
    CHECK(stated > actual / 2.0);
    CHECK(stated < 2.0 * actual);
  }
  CHECK(b.coulomb_deflection_curvature_stddev < scatter(d) / 3.0);
  // The estimates are the fit's, untouched by the bootstrap.
  CHECK(f.coulomb_deflection_rad == d.front());
  CHECK(p.fit.velocity_gain == K.front());
}

TEST_CASE("fit-plant --friction --bootstrap: what it cannot take is refused", "[ident][friction]") {
  ident::PlantFitJob job;
  job.friction_bootstrap = 12;
  CHECK_THROWS_WITH(job.validate(), Catch::Contains("with `FitOptions::friction`"));
  job.fit.friction = true;
  job.friction_bootstrap = 4;
  CHECK_THROWS_WITH(job.validate(), Catch::Contains("must be 8 to 1000 refits"));
  job.friction_bootstrap = 0;
  job.bootstrap_seed = 7;
  CHECK_THROWS_WITH(job.validate(), Catch::Contains("with `PlantFitJob::friction_bootstrap`"));
  // A closed-loop log's command depends on the joint: it cannot be replayed to a simulated one.
  model::PlantFit fit;
  fit.friction = model::PlantFriction{};
  model::Signals closed;
  closed.source = "closed.csv";
  closed.t = {0.0, 0.01};
  closed.u = {0.0, 1.0};
  closed.y = {0.0, 0.0};
  closed.r = {0.0, 0.1};
  closed.sample_time_s = 0.01;
  CHECK_THROWS_WITH(ident::friction_detail::bootstrap_friction(fit, {closed}, 8, 1, nullptr),
                    Catch::Contains("closed.csv") && Catch::Contains("closed-loop log's command depends on the joint"));
}
