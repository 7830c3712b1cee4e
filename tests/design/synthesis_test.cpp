#include "loopsmith/lti/state_space.hpp"
#include "loopsmith/design/synthesis.hpp"

#include <catch2/catch.hpp>
#include <fmt/format.h>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "loopsmith/model/discrete_compensator.hpp"
#include "loopsmith/error.hpp"
#include "loopsmith/io/gain_file.hpp"
#include "loopsmith/lti/discretize.hpp"
#include "loopsmith/lti/margins.hpp"
#include "loopsmith/io/compensator_file.hpp"
#include "loopsmith/io/plant_set.hpp"
#include "loopsmith/model/gains.hpp"
#include "loopsmith/model/plant.hpp"
#include "test_util.hpp"

using namespace loopsmith;
using C = std::complex<double>;

namespace {
model::PlantSet table1() { return io::read_plant_set(test::data_path("titan2/elbow_plants.toml")); }
model::Compensator eq1() { return io::read_compensator(test::data_path("titan2/eq1_compensator.toml")); }

// The drive peak of the loop as it runs, by a dense grid on the z-domain response (Tustin by
// complex substitution, the plant's ZOH by partial fractions): independent of the library.
double drive_peak_by_grid(const lti::TransferFunction& gc, const lti::TransferFunction& p, double T, double theta) {
  const double K = p.num()[0], a = p.den()[3], b = p.den()[2];
  double peak = 0.0;
  for (int i = 0; i < 100000; ++i) {
    const double w = 1e-3 * std::pow(std::numbers::pi / T / 1e-3, i / 99999.0) * (1 - 1e-9);
    const C z = std::polar(1.0, w * T);
    const C g = gc((2.0 / T) * (z - 1.0) / (z + 1.0));
    peak = std::max(peak, std::abs(g / (1.0 + g * test::zoh_third_order_by_hand(K, a, b, T, z))) * theta);
  }
  return peak;
}
}  // namespace

TEST_CASE("synthesis: Eq. 1 meets the paper's specs under loopsmith's checks at 120 Hz") {
  design::DesignSpecs specs;
  specs.sample_rate_hz = 120.0;
  specs.pm_min_deg = 75.0;  // "phase margin near 90 deg": Eq. 1 keeps 75.4 on its worst plant
  const auto e = design::evaluate(eq1(), table1().plants, specs, design::Objective::kCrossover);
  CHECK(e.feasible);
  CHECK(e.worst_gm_db >= 20.0);
  CHECK(20.0 * std::log10(e.max_drive_counts) < 60.0);  // Fig. 10
}

TEST_CASE("synthesis: the synthesized design passes every check, independently verified, and beats Eq. 1") {
  const auto set = table1();
  const auto base = eq1();
  design::DesignSpecs specs;
  specs.sample_rate_hz = 120.0;
  design::SynthesisOptions opt;  // crossover objective, seed 1
  const auto r = design::synthesize(set.plants, specs, opt, &base);
  REQUIRE(r.feasible);
  const auto e0 = design::evaluate(base, set.plants, specs, opt.objective);
  CHECK(r.evaluation.objective >= e0.objective);  // widest worst-case crossover: no worse than Eq. 1's
  CHECK(r.design.gain >= specs.stiffness_counts_per_rad * (1 - 1e-9));
  const double T = 1.0 / 120.0;
  for (const auto& p : set.plants) {
    const auto m = lti::sampled_margins(r.design.tf, p.tf, T);
    CHECK(m.closed_loop_stable);
    CHECK(m.gain_margin_db >= specs.gm_min_db - 1e-6);
    CHECK(m.phase_margin_deg >= specs.pm_min_deg - 1e-6);
    // Closed-loop poles as the roots of the characteristic polynomial (not the library's
    // eigenvalues), in the scaled w-plane: Re lambda < 0 is |z| < 1. (In z itself the cluster at
    // z = 1 of the two integrators and the slow lag loses the digits.)
    const auto e = lti::expand(lti::series(lti::tustin(lti::zpk(r.design.tf), T), lti::sampled_plant(lti::zpk(p.tf), T)));
    const double ratio = std::exp(e.log_ratio) * (e.negative ? -1.0 : 1.0);
    for (const auto& v : (e.den + ratio * e.num).roots()) CHECK(v.real() < 0.0);
    CHECK(drive_peak_by_grid(r.design.tf, p.tf, T, specs.theta_max_rad) <= specs.drive_limit_counts * (1 + 1e-6));
  }
}

TEST_CASE("synthesis: reproducible with a seed") {
  const auto set = table1();
  design::DesignSpecs specs;
  specs.sample_rate_hz = 120.0;
  design::SynthesisOptions opt;
  opt.global_evaluations = 1500;
  opt.seed = 7;
  const auto a = design::synthesize(set.plants, specs, opt, nullptr);
  const auto b = design::synthesize(set.plants, specs, opt, nullptr);
  CHECK(a.design.gain == b.design.gain);
  CHECK(a.design.zeros_rad_s == b.design.zeros_rad_s);
  CHECK(a.design.poles_rad_s == b.design.poles_rad_s);
  CHECK(a.design.ki == b.design.ki);
}

TEST_CASE("synthesis: specs that cannot be met give the best design and the binding constraint") {
  const auto set = table1();
  design::DesignSpecs specs;
  specs.sample_rate_hz = 120.0;
  specs.stiffness_counts_per_rad = 2e5;  // twenty times Eq. 1's stiffness ...
  specs.gm_min_db = 30.0;                // ... with more gain margin than Eq. 1 has
  design::SynthesisOptions opt;
  opt.global_evaluations = 1500;
  const auto r = design::synthesize(set.plants, specs, opt, nullptr);
  CHECK_FALSE(r.feasible);
  CHECK_FALSE(r.evaluation.binding.empty());
  CHECK(r.design.gain >= 2e5 * (1 - 1e-9));
}

TEST_CASE("gain file: write, read back, and the runtime config") {
  const auto c = eq1();
  model::GainFile g;
  model::GainFileJoint j;
  j.name = "elbow";
  j.sample_rate_hz = 120.0;
  j.compensator = c;
  j.discrete = model::discretize(c, 1.0 / 120.0, {});
  j.design.plant_set = "data/titan2/elbow_plants.toml";
  j.design.plants.push_back({"plant 1", 24.8, 75.6, 1.0, 1.6, 276.7, true});
  g.joints.push_back(j);
  model::GainFileJoint j2 = j;
  j2.name = "wrist";
  j2.sample_rate_hz = 200.0;
  j2.discrete = model::discretize(c, 1.0 / 200.0, {model::Discretization::kMatched, 0.0, false});
  g.joints.push_back(j2);
  const std::string text = io::format_gain_file(g);
  const auto back = io::parse_gain_file(text, "g.toml");
  REQUIRE(back.joints.size() == 2);
  const auto* e = back.find("elbow");
  REQUIRE(e);
  CHECK(e->compensator.gain == 10000.0);
  CHECK(e->discrete.sections.size() == 1);
  CHECK(e->discrete.sections[0].b0 == j.discrete.sections[0].b0);  // shortest round-trip text
  CHECK(e->discrete.sections[0].a2 == j.discrete.sections[0].a2);
  CHECK(e->design.plants.size() == 1);
  CHECK(back.find("wrist")->discrete.method == model::Discretization::kMatched);
  const auto cfg = model::servo_config(*e);
  CHECK(cfg.n_sections == 1);
  CHECK(cfg.ki == 100.0);
  CHECK(cfg.sample_time_s == Approx(1.0 / 120.0));
  // A gain file is a compensator file: its first joint's design.
  const auto as_comp = io::parse_compensator(text, "g.toml");
  CHECK(as_comp.gain == 10000.0);
  CHECK(as_comp.poles_rad_s == std::vector<double>{0.06, 15.0});
  // Bad gain files.
  auto err = [](const std::string& t) -> std::string {
    try {
      io::parse_gain_file(t, "g.toml");
    } catch (const InputError& x) {
      return x.what();
    }
    return "no error";
  };
  CHECK_THAT(err("x = 1\n"), Catch::Contains("not a gain file"));
  std::string bad = text;
  const std::string a2 = fmt::format("{}]", j.discrete.sections[0].a2);
  bad.replace(bad.find(a2), a2.size(), "1.5]");
  CHECK_THAT(err(bad), Catch::Contains("pole of modulus"));
}

TEST_CASE("synthesis: the limit-cycle objective shrinks the predicted friction cycle below Eq. 1's") {
  const auto set = table1();
  const auto base = eq1();
  design::DesignSpecs specs;
  specs.sample_rate_hz = 120.0;
  specs.stiction_ratio = 3.0;
  design::SynthesisOptions opt;
  opt.objective = design::Objective::kLimitCycle;
  opt.global_evaluations = 1500;
  opt.local_evaluations = 500;
  const auto r = design::synthesize(set.plants, specs, opt, &base);
  REQUIRE(r.feasible);
  const auto e0 = design::evaluate(base, set.plants, specs, design::Objective::kLimitCycle);
  CHECK(e0.max_limit_cycle_rad > 0.0);
  CHECK(r.evaluation.max_limit_cycle_rad <= e0.max_limit_cycle_rad);
  // Never below the breakaway amplitude (1 + r) d / 2, where the load starts to move at all.
  CHECK(r.evaluation.max_limit_cycle_rad >= 0.5 * (1.0 + 3.0) * 0.001);
}

TEST_CASE("synthesis: a parameter that ends on its search bound is reported, with the option that sets it") {
  // Each parameter is checked against its box here, from the design itself: a parameter on a
  // bound (within 0.1 %) is reported, one inside is not. The default search at 120 Hz ends with
  // the second lag pole on the corners' lower end (0.003 rad/s), so at least one is.
  const auto set = table1();
  design::DesignSpecs specs;
  specs.sample_rate_hz = 120.0;
  const design::SynthesisOptions opt;
  const auto r = design::synthesize(set.plants, specs, opt, nullptr);
  const auto on = [](double v, double bound) { return std::abs(std::log10(v / bound)) < 4.3e-4; };
  std::vector<std::string> expected;
  if (on(r.design.gain, specs.stiffness_counts_per_rad * opt.gain_max_factor)) expected.push_back("the gain");
  for (std::size_t k = 0; k < r.design.zeros_rad_s.size(); ++k)
    if (on(r.design.zeros_rad_s[k], opt.corner_min_rad_s) || on(r.design.zeros_rad_s[k], opt.corner_max_rad_s))
      expected.push_back(fmt::format("zero {}", k + 1));
  for (std::size_t k = 0; k < r.design.poles_rad_s.size(); ++k)
    if (on(r.design.poles_rad_s[k], opt.corner_min_rad_s) || on(r.design.poles_rad_s[k], opt.corner_max_rad_s))
      expected.push_back(fmt::format("pole {}", k + 1));
  if (on(r.design.ki, opt.ki_min) || on(r.design.ki, opt.ki_max)) expected.push_back("ki");
  REQUIRE(r.on_bounds.size() == expected.size());
  for (std::size_t k = 0; k < expected.size(); ++k) {
    INFO(r.on_bounds[k]);
    CHECK(r.on_bounds[k].rfind(expected[k], 0) == 0);
    CHECK(r.on_bounds[k].find("`SynthesisOptions::") != std::string::npos);
  }
  CHECK_FALSE(expected.empty());
}
