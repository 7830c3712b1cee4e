// design-comp's discrete form never makes the loop that runs worse than Tustin's plain map.
#include "loopsmith/design/compensator_design.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <cmath>

#include "loopsmith/model/compensator.hpp"
#include "loopsmith/model/plant.hpp"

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
