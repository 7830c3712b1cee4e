// Eqs. 8-9 step by step against the equations worked by hand.
#include <catch2/catch.hpp>
#include <limits>

#include "loopsmith/runtime/base_sensor_control.hpp"

using namespace loopsmith::runtime;

TEST_CASE("P + base sensor: Eqs. 8 and 9, period by period", "[runtime][base_sensor]") {
  const BaseSensorEstimator<3> est(titan_ii_links());
  BaseSensorGains<3> g;
  g.K_p = {100.0, 200.0, 300.0};
  g.K_ff = {0.5, 0.25, 2.0};
  g.K_int = {10.0, 20.0, 30.0};
  g.integral_limit_counts = 50.0;
  const double T = 0.007;
  BaseSensorController<3> c(est, g, T);
  const Wrench gravity{{0.0, 0.0, -755.0}, {12.0, -40.0, 3.0}};
  c.start(gravity);
  const std::array<double, 3> q{0.1, 0.5, -1.0};
  const std::array<double, 3> qd{0.1, 0.51, -0.98};
  // A wrench change the estimator turns into joint torques: 5 Nm about z (joint 1), a force.
  Wrench now = gravity;
  now.moment.z() += -5.0;
  now.force.x() += 30.0;
  std::array<double, 3> tau{};
  est.estimate(q, now - gravity, tau);
  std::array<double, 3> u{};
  double integral[3] = {0, 0, 0};
  for (int k = 0; k < 40; ++k) {
    c.step(qd, q, now, u);
    for (int i = 0; i < 3; ++i) {
      const double tau_des = g.K_p[static_cast<std::size_t>(i)] * (qd[static_cast<std::size_t>(i)] - q[static_cast<std::size_t>(i)]);
      integral[i] = std::clamp(integral[i] + g.K_int[static_cast<std::size_t>(i)] * (tau_des - tau[static_cast<std::size_t>(i)]) * T, -50.0, 50.0);
      CHECK(u[static_cast<std::size_t>(i)] == Approx(g.K_ff[static_cast<std::size_t>(i)] * tau_des + integral[i]).margin(1e-12));
    }
  }
  CHECK(c.torque_estimate()[0] == Approx(5.0).margin(1e-12));  // tau_1 = -M_z
  // The integral of joint 3 hit its clamp (tau_des 6 Nm for 0.28 s at 30 counts/(Nm s)).
  CHECK(std::abs(integral[2]) == Approx(50.0));
  // start() again clears the integrals: the first command is the feedforward plus one period.
  c.start(now);
  c.step(qd, q, now, u);
  CHECK(u[1] == Approx(0.25 * 200.0 * 0.01 + 20.0 * (200.0 * 0.01) * T));
}

TEST_CASE("P + base sensor: a non-finite input faults to the safe output in the same period, latched",
          "[runtime][base_sensor]") {
  const BaseSensorEstimator<3> est(titan_ii_links());
  BaseSensorGains<3> g;
  g.K_p = {100.0, 200.0, 300.0};
  g.K_ff = {0.5, 0.25, 2.0};
  g.K_int = {10.0, 20.0, 30.0};
  const Wrench gravity{{0.0, 0.0, -755.0}, {12.0, -40.0, 3.0}};
  const std::array<double, 3> q{0.1, 0.5, -1.0};
  const std::array<double, 3> qd{0.1, 0.51, -0.98};
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  // Each trigger: a NaN position, an infinite reference, a NaN in the wrench, gains so large that
  // the command overflows.
  for (int trigger = 0; trigger < 4; ++trigger) {
    BaseSensorGains<3> gg = g;
    if (trigger == 3) gg.K_ff = {1e308, 1e308, 1e308};
    BaseSensorController<3> c(est, gg, 0.007);
    c.start(gravity);
    std::array<double, 3> u{};
    if (trigger != 3) REQUIRE(c.step(qd, q, gravity, u) == BaseSensorStatus::kOk);
    auto q1 = q, qd1 = qd;
    Wrench w = gravity;
    if (trigger == 0) q1[1] = nan;
    if (trigger == 1) qd1[2] = inf;
    if (trigger == 2) w.force.y() = nan;
    if (trigger == 3) qd1[0] = 1e10;
    CHECK(c.step(qd1, q1, w, u) == BaseSensorStatus::kFault);
    CHECK(u == std::array<double, 3>{0.0, 0.0, 0.0});
    CHECK(c.faulted());
    // Latched: good inputs do not clear it; start() does.
    CHECK(c.step(qd, q, gravity, u) == BaseSensorStatus::kFault);
    CHECK(u == std::array<double, 3>{0.0, 0.0, 0.0});
    c.start(gravity);
    CHECK_FALSE(c.faulted());
  }
}
