// sweep sim's rig model against closed forms: drift from the valve bias, the deadzone that
// swallows it, the proportional loop's steady state, quantization, clipping and the seed; the
// friction element against its describing function and a finely sampled path.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <Eigen/Dense>

#include "loopsmith/ident/excitation.hpp"
#include "loopsmith/ident/frf.hpp"
#include "loopsmith/ident/rig_sim.hpp"
#include "loopsmith/io/log_csv.hpp"
#include "loopsmith/lti/discretize.hpp"
#include "loopsmith/model/nonlinearity.hpp"
#include "test_util.hpp"

using namespace loopsmith;

namespace {
const lti::TransferFunction kPlant1({0.0005311}, {0.0007501, 0.01935, 1.0, 0.0});
constexpr double K = 0.0005311, b = 0.01935;
}  // namespace

TEST_CASE("a valve bias drifts an integrating joint at K bias rad/s", "[ident][rig]") {
  ident::RigOptions o;
  o.bias_counts = 20.0;
  const std::vector<double> zero(1200, 0.0);  // 10 s at 120 Hz
  const auto log = ident::simulate_rig(kPlant1, zero, o);
  // Step response of K/(s(a s^2 + b s + 1)) to a constant v: K v (t - b) + decaying terms.
  const double t = log.t.back();
  CHECK(log.y.back() == Approx(K * 20.0 * (t - b)).epsilon(1e-9));
  o.deadzone_counts = 25.0;  // overlap wider than the bias: no flow
  const auto still = ident::simulate_rig(kPlant1, zero, o);
  CHECK(still.y.back() == 0.0);
}

TEST_CASE("the proportional loop settles where kp e + bias = 0", "[ident][rig]") {
  ident::RigOptions o;
  o.bias_counts = 30.0;
  o.kp_counts_per_rad = 5000.0;
  const std::vector<double> r(2400, 0.1);
  const auto log = ident::simulate_rig(kPlant1, r, o);
  REQUIRE(log.r.size() == r.size());
  // u = round(kp (r - y)) is an integer: the loop rests where u = -30, y = r + 30 / kp
  // within half a count.
  CHECK(log.u.back() == -30.0);
  CHECK(std::abs(log.y.back() - (0.1 + 30.0 / 5000.0)) <= 0.5 / 5000.0);
}

TEST_CASE("DAC and resolver quantization, clipping, and a reproducible seed", "[ident][rig]") {
  ident::RigOptions o;
  o.resolver_count_rad = 2.0 * std::numbers::pi / 4096.0;
  o.noise_rad = 1e-3;
  o.seed = 7;
  std::vector<double> e(600);
  for (std::size_t k = 0; k < e.size(); ++k) e[k] = 3000.0 * std::sin(0.05 * static_cast<double>(k)) + 0.3;
  const auto a = ident::simulate_rig(kPlant1, e, o);
  for (std::size_t k = 0; k < e.size(); ++k) {
    CHECK(a.u[k] == std::clamp(std::round(e[k]), -2048.0, 2047.0));
    const double counts = a.y[k] / o.resolver_count_rad;
    CHECK(std::abs(counts - std::round(counts)) < 1e-6);
  }
  const auto same = ident::simulate_rig(kPlant1, e, o);
  CHECK(same.y == a.y);
  o.seed = 8;
  const auto other = ident::simulate_rig(kPlant1, e, o);
  CHECK(other.y != a.y);
}

TEST_CASE("rig options that break a rule are usage errors", "[ident][rig][bad]") {
  const std::vector<double> e(10, 0.0);
  ident::RigOptions o;
  o.sample_rate_hz = -1;
  CHECK_THROWS(ident::simulate_rig(kPlant1, e, o));
  o = {};
  o.noise_rad = -1;
  CHECK_THROWS(ident::simulate_rig(kPlant1, e, o));
  o = {};
  CHECK_THROWS(ident::simulate_rig(lti::TransferFunction({1.0, 1.0}, {1.0, 2.0}), e, o));
}

TEST_CASE("friction in the rig: the joint's response is the stick-slip describing function times the plant's", "[ident][rig]") {
  // y = element(x), x the actuator's steady sinusoid X = P(jw) U: the first harmonic of y is
  // N(|X|) X (model/nonlinearity.hpp, its closed form), so the stepped sine of the joint reads
  // H = N(|P U|) P, P the ZOH response worked by hand. d = 2 mrad, r = 3: at 300 counts the
  // actuator's amplitude runs from 80 mrad at 2 rad/s (N near 1) down through the threshold
  // (1 + r) d / 2 = 4 mrad, where the joint stops moving.
  const double d = 0.002, r = 3.0, T = 1.0 / 120.0;
  ident::SteppedSineOptions p;
  p.amplitude_counts = 300.0;
  const auto e = ident::stepped_sine(p);
  ident::RigOptions o;
  o.coulomb_deflection_rad = d;
  o.stiction_ratio = r;
  const auto log = ident::simulate_rig(kPlant1, e.u, o);
  model::LogTable table;
  table.names = {"t", "u", "y", "w_rad_s"};
  table.columns = {log.t, log.u, log.y, e.w_rad_s};
  table.lines.resize(log.t.size());
  const auto f = ident::analyze_stepped_sine(io::load_signals(table, {}));
  const auto element = model::make_stick_slip(d, r);
  int checked = 0;
  for (std::size_t i = 0; i < f.w_rad_s.size(); ++i) {
    const double w = f.w_rad_s[i];
    const auto P = test::zoh_third_order_by_hand(K, 0.0007501, b, T, std::exp(std::complex<double>(0.0, w * T)));
    const double X = std::abs(P) * p.amplitude_counts;
    if (X < 3.0 * element->threshold()) continue;  // near the threshold the joint hardly moves
    INFO("w = " << w << ", actuator amplitude " << X);
    const auto expected = model::describing_function(*element, X) * P;
    CHECK(std::abs(f.h[i] / expected - 1.0) < 4e-3);  // the DAC's rounding of u, through P and N's slope
    ++checked;
  }
  CHECK(checked >= 12);
}

TEST_CASE("friction in the rig follows the actuator's path between samples", "[ident][rig]") {
  // Reference: the plant at 1024 substeps a sample, the element moved at every one (no turning
  // point located, the path sampled finely instead), read at the samples. The rig (32 substeps,
  // turning points by parabola) matches it to 2e-6 of the motion; the element moved only at the
  // samples is off by 1e-3 of it and more (the actuator turns between them, the joint sticks
  // elsewhere).
  const double d = 0.001, r = 2.0, T = 1.0 / 120.0;
  std::vector<double> u;
  for (int k = 0; k < 1200; ++k) u.push_back(std::round(400.0 * std::sin(35.0 * k * T) + 150.0 * std::sin(90.0 * k * T)));
  ident::RigOptions o;
  o.coulomb_deflection_rad = d;
  o.stiction_ratio = r;
  const auto log = ident::simulate_rig(kPlant1, u, o);
  auto fine = [&](int sub, bool every_substep) {
    const auto z = lti::zoh_state_space(kPlant1, T / sub);
    Eigen::VectorXd x = Eigen::VectorXd::Zero(z.Phi.rows());
    const auto el = model::make_stick_slip(d, r);
    model::ElementState s{0.0, 0.0, 0};
    std::vector<double> y;
    for (double v : u) {
      y.push_back(s.y);
      for (int j = 0; j < sub; ++j) {
        x = z.Phi * x + z.Gamma * v;
        if (every_substep || j + 1 == sub) s = el->step(s, z.C.dot(x));
      }
    }
    return y;
  };
  const auto reference = fine(1024, true), samples_only = fine(1024, false);
  double scale = 0.0, err = 0.0, err_samples = 0.0;
  for (std::size_t k = 0; k < u.size(); ++k) {
    scale = std::max(scale, std::abs(reference[k]));
    err = std::max(err, std::abs(log.y[k] - reference[k]));
    err_samples = std::max(err_samples, std::abs(samples_only[k] - reference[k]));
  }
  INFO("joint motion " << scale << " rad; rig off by " << err << ", samples only by " << err_samples);
  CHECK(err < 2e-6 * scale);
  CHECK(err_samples > 1e-3 * scale);
}

TEST_CASE("friction options refused", "[ident][rig]") {
  const std::vector<double> zero(10, 0.0);
  ident::RigOptions o;
  o.coulomb_deflection_rad = -1e-3;
  CHECK_THROWS_WITH(ident::simulate_rig(kPlant1, zero, o), Catch::Contains("coulomb_deflection_rad"));
  o.coulomb_deflection_rad = 1e-3;
  o.stiction_ratio = 0.5;
  CHECK_THROWS_WITH(ident::simulate_rig(kPlant1, zero, o), Catch::Contains("at least 1"));
  o.stiction_ratio = 2.0;
  o.input_delay_s = 0.01;
  CHECK_THROWS_WITH(ident::simulate_rig(kPlant1, zero, o), Catch::Contains("input delay"));
}
