// fit-plant --hydraulic (ident/hydraulic_fit.hpp): the hydraulic joint fitted to logs of sweep
// sim --rig hydraulic (sim::from_plant's joint of each Table 1 plant, Karnopp friction on its
// torque, the square-root valve), its linearization against the rig's (sim::linearization, the
// formula of sim/hydraulic_joint.hpp, worked from the joint's physical parameters).
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <fmt/format.h>

#include "loopsmith/ident/excitation.hpp"
#include "loopsmith/ident/fit.hpp"
#include "loopsmith/ident/frf.hpp"
#include "loopsmith/ident/hydraulic_fit.hpp"
#include "loopsmith/io/log_csv.hpp"
#include "loopsmith/io/plant_set.hpp"
#include "loopsmith/sim/hydraulic_joint.hpp"
#include "plant_truth.hpp"
#include "rig_log_table.hpp"
#include "test_util.hpp"

using namespace loopsmith;

namespace {

model::Signals to_signals(const model::RigLog& log) { return io::load_signals(test::rig_log_table(log), {}); }

// The rig's test of a joint: a stepped sine scheduled for 20 mrad on `nominal`, 120 Hz, a 12-bit
// resolver, 0.2 mrad of noise, rig's bias, deadzone and seed.
model::Signals hydraulic_log(const sim::HydraulicJointParams& p, const lti::TransferFunction& nominal,
                             model::RigInstruments rig) {
  ident::SteppedSineOptions so;
  so.target_amplitude_rad = 0.02;
  rig.resolver_count_rad = 2.0 * std::numbers::pi / 4096.0;
  rig.noise_rad = 2e-4;
  return to_signals(sim::simulate_hydraulic_rig(p, ident::stepped_sine(so, &nominal).u, rig));
}

// What fit-plant starts the hydraulic fit from: the linear time-domain fit, or the
// frequency-domain one where that has no resonance.
model::PlantFit linear_start(const model::Signals& s, ident::FitOptions& o) {
  o.sample_rate_hz = 1.0 / s.sample_time_s;
  const auto f = ident::fit_frequency_response(ident::analyze_stepped_sine(s), o);
  auto t = ident::fit_time_domain(s, f, o);
  return t.wn_rad_s > 0.0 ? t : f;
}

}  // namespace

TEST_CASE("the hydraulic fit's joint, J = D = 1, moves as the physical joint it was divided out of", "[ident][hydraulic]") {
  // estimate_of divides J and D out (by hand: the header's g, k, lambda, beta, A_s); joint_of
  // builds the joint with both 1. The two joints, the same command, the same steps: the same
  // position to rounding, stuck and slipping (friction at 10 % of the capacity), and the
  // estimate's linearization is sim::linearization's.
  const auto set = io::read_plant_set(test::data_path("titan2/elbow_plants.toml"));
  for (const auto& plant : set.plants) {
    const sim::HydraulicJointParams p = sim::from_plant(plant.tf);
    const auto e = ident::estimate_of(p);
    const auto lin = test::plant_truth(sim::linearization(p));
    CHECK(e.velocity_gain == Approx(lin.K).epsilon(1e-12));
    CHECK(e.wn_rad_s == Approx(lin.wn).epsilon(1e-12));
    CHECK(e.zeta == Approx(lin.zeta).epsilon(1e-12));
    CHECK(e.coulomb_acceleration / e.supply_acceleration == Approx(0.10).epsilon(1e-12));
    std::vector<double> u;
    for (int k = 0; k < 1200; ++k) u.push_back(300.0 * std::sin(0.02 * k) + 150.0 * std::sin(0.11 * k));
    const double T = 1.0 / 120.0;
    const auto normalized = ident::hydraulic_response(ident::joint_of(e, p.stick_velocity), u, 3.0, 0.1, T, 8);
    model::HydraulicJoint physical(p, T / 8, true);
    double moved = 0.0, stuck = 0.0;
    for (std::size_t k = 0; k < u.size(); ++k) {
      CHECK(normalized[k] == Approx(0.1 + physical.state().theta).margin(1e-12 + 1e-9 * std::abs(physical.state().theta)));
      (physical.state().stuck ? stuck : moved) += 1.0;
      physical.step(u[k] + 3.0, T);
    }
    CHECK(stuck > 10.0);  // both regimes ran
    CHECK(moved > 10.0);
  }
}

namespace {

// Fits each case (a Table 1 plant's index, the friction's share of the capacity) and checks the
// linearization within 3 %, the valve and the friction; a heavy case (over 5 %) may instead end
// in another minimum, which the fit must say: how many did.
int check_hydraulic_fits(const std::vector<std::pair<std::size_t, double>>& cases, std::uint64_t seed) {
  const auto set = io::read_plant_set(test::data_path("titan2/elbow_plants.toml"));
  int heavy_refused = 0;
  for (const auto& [index, fraction] : cases) {
    const auto& plant = set.plants[index];
    sim::FromPlantOptions fo;
    fo.coulomb_fraction = fraction;
    fo.stiction_fraction = 1.5 * fraction;
    const sim::HydraulicJointParams p = sim::from_plant(plant.tf, fo);
    const auto lin = test::plant_truth(sim::linearization(p));
    model::RigInstruments rig;
    rig.bias_counts = 8.0;
    rig.seed = ++seed;
    const auto s = hydraulic_log(p, set.plants[0].tf, rig);
    ident::FitOptions o;
    const auto t = linear_start(s, o);
    const auto t0 = std::chrono::steady_clock::now();
    const auto h = ident::fit_hydraulic_joint({&s}, t, o);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto truth = ident::estimate_of(p);
    REQUIRE(h.hydraulic);
    const auto& e = *h.hydraulic;
    // Each fit's figures against the truth's, in the test's output.
    WARN(fmt::format("{} friction {}: K {:+.2f} % wn {:+.2f} % zeta {:+.2f} % (linear fit {:+.1f} {:+.1f} {:+.1f}) "
                     "share {:.3f} ({:.3f}) A_s {:.4g} ({:.4g}) fc {:.4g} ({:.4g}) fs {:.4g} ({:.4g}) bias {:.3f} "
                     "{} it {} {:.1f} s {}",
                     plant.name, fraction, 100 * (h.velocity_gain / lin.K - 1), 100 * (h.wn_rad_s / lin.wn - 1),
                     100 * (h.zeta / lin.zeta - 1), 100 * (t.velocity_gain / lin.K - 1),
                     100 * (t.wn_rad_s / lin.wn - 1), 100 * (t.zeta / lin.zeta - 1), e.leakage_share,
                     truth.leakage_share, e.supply_acceleration, truth.supply_acceleration, e.coulomb_acceleration,
                     truth.coulomb_acceleration, e.stiction_acceleration, truth.stiction_acceleration, h.bias_counts,
                     h.message, h.iterations, secs, h.friction_note));
    if (fraction > 0.05 && !h.converged) {
      // A tenth of the capacity: where the search ends in another minimum the fit must say so,
      // not write the plant (fit-plant exit 3); the caller says how many may.
      CHECK_THAT(h.message, Catch::Contains("the hydraulic joint does not explain the log"));
      ++heavy_refused;
      continue;
    }
    CHECK(h.converged);
    CHECK(test::close(h.velocity_gain, lin.K, 0.03));
    CHECK(test::close(h.wn_rad_s, lin.wn, 0.03));
    CHECK(test::close(h.zeta, lin.zeta, 0.03));
    // The valve's pressure drop and the friction as shares of the capacity.
    CHECK(test::close(e.supply_acceleration, truth.supply_acceleration, 0.05));
    if (fraction > 0.0) {
      CHECK(test::close(e.coulomb_acceleration, truth.coulomb_acceleration, 0.10));
    } else {
      CHECK(e.coulomb_acceleration == 0.0);
      CHECK_THAT(h.friction_note, Catch::Contains("the log shows no friction"));
    }
  }
  return heavy_refused;
}

}  // namespace

TEST_CASE("fit-plant --hydraulic: the linearization of hydraulic joints within 3 %", "[ident][hydraulic]") {
  // Every plant with friction at 2 % of the capacity, two without.
  CHECK(check_hydraulic_fits({{0, 0.0}, {2, 0.0}, {0, 0.02}, {1, 0.02}, {2, 0.02}, {3, 0.02}}, 70) == 0);
}

// A tenth of the capacity (sweep sim --rig hydraulic's default) on every plant, and plant 3 at a
// twentieth: the joint sticks at every reversal and the linear fit is 9-23 % off in K. Every case
// found, K, wn, zeta within 3 % (measured: within 2.1 %; plant 1 was refused, its search 8 % off
// in K on the stiction's bound, before a joint there was solved from the other shape). Two test
// cases, so that ctest runs them side by side.
TEST_CASE("fit-plant --hydraulic under heavy friction, plants 1 and 2: the linearization within 3 %", "[ident][hydraulic]") {
  CHECK(check_hydraulic_fits({{0, 0.10}, {1, 0.10}}, 76) == 0);
}

TEST_CASE("fit-plant --hydraulic under heavy friction, plants 3 and 4: the linearization within 3 %", "[ident][hydraulic]") {
  CHECK(check_hydraulic_fits({{2, 0.10}, {3, 0.10}, {2, 0.05}}, 78) == 0);
}



TEST_CASE("fit-plant --hydraulic fails a log its joint does not explain", "[ident][hydraulic]") {
  // A valve with a deadzone of 80 counts, which the fitted joint has not: the residuals follow the
  // motion (correlated over many samples), and the fit says so instead of writing a plant.
  const auto set = io::read_plant_set(test::data_path("titan2/elbow_plants.toml"));
  sim::FromPlantOptions fo;
  fo.coulomb_fraction = 0.02;
  fo.stiction_fraction = 0.03;
  const sim::HydraulicJointParams p = sim::from_plant(set.plants[1].tf, fo);
  model::RigInstruments rig;
  rig.deadzone_counts = 80.0;
  rig.seed = 9;
  const auto s = hydraulic_log(p, set.plants[0].tf, rig);
  ident::FitOptions o;
  const auto t = linear_start(s, o);
  const auto h = ident::fit_hydraulic_joint({&s}, t, o);
  const auto lin = test::plant_truth(sim::linearization(p));
  INFO(fmt::format("K {:+.2f} % wn {:+.2f} % zeta {:+.2f} %: {}", 100 * (h.velocity_gain / lin.K - 1),
                   100 * (h.wn_rad_s / lin.wn - 1), 100 * (h.zeta / lin.zeta - 1), h.message));
  CHECK(!h.converged);
  CHECK_THAT(h.message, Catch::Contains("the hydraulic joint does not explain the log"));
}

