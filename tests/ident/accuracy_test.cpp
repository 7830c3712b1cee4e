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
#include "test_util.hpp"
#include "rig_log_table.hpp"

using namespace loopsmith;

namespace {

struct Truth {
  double K, wn, zeta;
};

Truth truth_of(const lti::TransferFunction& p) {
  // K / (a s^3 + b s^2 + s): wn = 1/sqrt(a), zeta = b / (2 sqrt(a)), by hand.
  const double a = p.den()[3] / p.den()[1], b = p.den()[2] / p.den()[1];
  return {p.num()[0] / p.den()[1], 1.0 / std::sqrt(a), b / (2.0 * std::sqrt(a))};
}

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
