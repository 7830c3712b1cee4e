// Identification accuracy: logs made by the rig simulation from each Table 1 plant at 120 Hz,
// stepped and chirp, open and closed loop, with DAC and resolver quantization, noise and valve
// bias, fitted back: K within 0.5 %, natural frequency within 1 %, damping within 5 %.
// The truth is the plant the log was made from (Table 1, data/titan2/elbow_plants.toml).
#include <catch2/catch.hpp>
#include <cmath>
#include <fmt/format.h>

#include "loopsmith/ident/excitation.hpp"
#include "loopsmith/ident/fit.hpp"
#include "loopsmith/ident/frf.hpp"
#include "loopsmith/ident/rig_sim.hpp"
#include "loopsmith/io/plant_set.hpp"
#include "loopsmith/io/log_csv.hpp"
#include "loopsmith/sim/hydraulic_joint.hpp"
#include "test_util.hpp"
#include "plant_truth.hpp"
#include "rig_log_table.hpp"

using namespace loopsmith;

namespace {

using Truth = test::PlantTruth;
constexpr auto truth_of = test::plant_truth;

model::Signals to_signals(const model::RigLog& log) { return io::load_signals(test::rig_log_table(log), {}); }

enum class Kind { kStepped, kChirp };

// The test plans as an engineer would: open-loop steps scheduled for 0.02 rad on a nominal model
// (plant 1, whatever the joint), within 1000 counts; a 400-count chirp; closed loop, a 0.05 rad
// reference through kp = 8000 counts/rad.
model::RigLog make_log(const lti::TransferFunction& plant, const lti::TransferFunction& nominal, Kind kind,
                       bool closed, std::uint64_t seed) {
  ident::RigOptions rig;
  rig.bias_counts = 12.5;
  rig.resolver_count_rad = 2.0 * std::numbers::pi / 4096.0;
  rig.noise_rad = 5e-4;
  rig.seed = seed;
  std::vector<double> e;
  if (kind == Kind::kStepped) {
    ident::SteppedSineOptions o;
    if (closed) {
      o.amplitude_counts = 0.05;  // reference amplitude [rad]
      o.limit_counts = 1.0;
    } else {
      o.target_amplitude_rad = 0.02;
    }
    e = ident::stepped_sine(o, &nominal).u;
  } else {
    ident::ChirpOptions o;
    o.amplitude_counts = closed ? 0.05 : 400.0;
    o.limit_counts = closed ? 1.0 : 1000.0;
    e = ident::log_chirp(o).u;
  }
  if (closed) rig.kp_counts_per_rad = 8000.0;
  return ident::simulate_rig(plant, e, rig);
}

}  // namespace

TEST_CASE("fit-plant recovers every Table 1 plant from simulated rig logs", "[ident][accuracy]") {
  const auto set = io::read_plant_set(test::data_path("titan2/elbow_plants.toml"));
  std::uint64_t seed = 11;
  for (const auto& plant : set.plants) {
    const Truth truth = truth_of(plant.tf);
    for (const Kind kind : {Kind::kStepped, Kind::kChirp})
      for (const bool closed : {false, true}) {
        const auto s = to_signals(make_log(plant.tf, set.plants[0].tf, kind, closed, ++seed));
        const auto frf = kind == Kind::kStepped ? ident::analyze_stepped_sine(s) : ident::analyze_welch(s);
        ident::FitOptions o;
        o.sample_rate_hz = 1.0 / s.sample_time_s;
        const auto f = ident::fit_frequency_response(frf, o);
        const auto t = ident::fit_time_domain(s, f, o);
        for (const auto* fit : {&f, &t}) {
          INFO(fmt::format("{} {} {} {}: K {:.7g} ({:.7g}) wn {:.6g} ({:.6g}) zeta {:.5g} ({:.5g}); {}", plant.name,
                           kind == Kind::kStepped ? "stepped" : "chirp", closed ? "closed" : "open", fit->domain,
                           fit->velocity_gain, truth.K, fit->wn_rad_s, truth.wn, fit->zeta, truth.zeta, fit->message));
          CHECK(fit->converged);
          CHECK(test::close(fit->velocity_gain, truth.K, 0.005));
          CHECK(test::close(fit->wn_rad_s, truth.wn, 0.01));
          CHECK(test::close(fit->zeta, truth.zeta, 0.05));
        }
        // The time-domain fit also finds the valve bias the log was made with.
        CHECK(std::abs(t.bias_counts - 12.5) < 0.5);
      }
  }
}

TEST_CASE("fit-plant on a hydraulic joint built from each Table 1 plant: against its linearization", "[ident][accuracy]") {
  // sweep sim --rig hydraulic without friction: the square-root valve, the oil and the leakage of
  // a joint whose linearization in motion at zero command (sim::linearization) is the plant. A
  // 200-count stepped sine at 120 Hz, 12-bit resolver, 0.2 mrad noise: K and wn within 3 % of the
  // linearization's; zeta within 3 % where the plant is well damped. In motion the valve's
  // flow-pressure slope K_c (0 at u = 0) adds damping: zeta comes out above the linearization's,
  // by 7.6 % on plant 2 (zeta 0.14), where a little added damping is a large share of it (the
  // valve is fit-plant --hydraulic's model: hydraulic_fit_test.cpp).
  const auto set = io::read_plant_set(test::data_path("titan2/elbow_plants.toml"));
  std::uint64_t seed = 40;
  for (const auto& plant : set.plants) {
    sim::FromPlantOptions fo;
    fo.coulomb_fraction = fo.stiction_fraction = 0.0;
    const sim::HydraulicJointParams p = sim::from_plant(plant.tf, fo);
    const Truth lin = truth_of(sim::linearization(p));
    ident::SteppedSineOptions so;
    so.amplitude_counts = 200.0;
    model::RigInstruments rig;
    rig.resolver_count_rad = 2.0 * std::numbers::pi / 4096.0;
    rig.noise_rad = 2e-4;
    rig.seed = ++seed;
    const auto s = to_signals(sim::simulate_hydraulic_rig(p, ident::stepped_sine(so, &plant.tf).u, rig));
    ident::FitOptions o;
    o.sample_rate_hz = 1.0 / s.sample_time_s;
    const auto f = ident::fit_frequency_response(ident::analyze_stepped_sine(s), o);
    const auto t = ident::fit_time_domain(s, f, o);
    INFO(fmt::format("{}: K {:.7g} ({:.7g}) wn {:.6g} ({:.6g}) zeta {:.5g} ({:.5g}); {}", plant.name, t.velocity_gain,
                     lin.K, t.wn_rad_s, lin.wn, t.zeta, lin.zeta, t.message));
    REQUIRE(t.converged);
    CHECK(test::close(t.velocity_gain, lin.K, 0.03));
    CHECK(test::close(t.wn_rad_s, lin.wn, 0.03));
    CHECK(t.zeta > lin.zeta);
    if (lin.zeta > 0.25) CHECK(test::close(t.zeta, lin.zeta, 0.03));
  }
}

TEST_CASE("a response point where the joint never moved is left out of the fit", "[ident]") {
  // A stepped sine's top steps, all under one resolver count: H = 0, coherence 0, no scatter.
  // The fit without them equals the fit of the response with them; motionless_points names them.
  const auto set = io::read_plant_set(test::data_path("titan2/elbow_plants.toml"));
  ident::RigOptions rig;
  rig.resolver_count_rad = 2.0 * std::numbers::pi / 4096.0;
  rig.noise_rad = 2e-4;
  ident::SteppedSineOptions so;
  so.amplitude_counts = 200.0;
  so.w_max_rad_s = 60.0;  // (every step moves the joint by several counts)
  const auto s = to_signals(ident::simulate_rig(set.plants[0].tf, ident::stepped_sine(so, &set.plants[0].tf).u, rig));
  model::FrequencyResponse frf = ident::analyze_stepped_sine(s);
  REQUIRE(ident::motionless_points(frf).empty());
  model::FrequencyResponse dead = frf;
  for (std::size_t i = dead.w_rad_s.size() - 3; i < dead.w_rad_s.size(); ++i) {
    dead.h[i] = 0.0;
    dead.coherence[i] = 0.0;
    if (!dead.log_stddev.empty()) dead.log_stddev[i] = std::numeric_limits<double>::quiet_NaN();
  }
  CHECK(ident::motionless_points(dead).size() == 3);
  model::FrequencyResponse kept = frf;
  for (auto* v : {&kept.w_rad_s, &kept.coherence, &kept.log_stddev, &kept.noise_db, &kept.distortion_db,
                  &kept.distortion_floor_db, &kept.level})
    if (v->size() == frf.w_rad_s.size()) v->resize(v->size() - 3);
  kept.h.resize(kept.h.size() - 3);
  ident::FitOptions o;
  o.sample_rate_hz = 1.0 / s.sample_time_s;
  const auto with_dead = ident::fit_frequency_response(dead, o), without = ident::fit_frequency_response(kept, o);
  REQUIRE(with_dead.converged);
  CHECK(with_dead.points == without.points);
  CHECK(with_dead.velocity_gain == Approx(without.velocity_gain).epsilon(1e-12));
  CHECK(with_dead.wn_rad_s == Approx(without.wn_rad_s).epsilon(1e-12));
  CHECK(with_dead.zeta == Approx(without.zeta).epsilon(1e-12));
}
