// sweep sim's rig model against closed forms: drift from the valve bias, the deadzone that
// swallows it, the proportional loop's steady state, quantization, clipping and the seed.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "loopsmith/ident/rig_sim.hpp"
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
