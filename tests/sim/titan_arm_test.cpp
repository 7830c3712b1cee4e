// The simulated Titan II arm: its weight on the base sensor, its joints built from the elbow's
// plant, friction that holds and breaks, and a proportional-integral position loop that moves
// the elbow where it is told.
#include <catch2/catch.hpp>
#include <cmath>

#include "loopsmith/sim/titan_arm.hpp"

using namespace loopsmith;

TEST_CASE("Titan II arm: weight, actuators and friction", "[sim][titan]") {
  sim::TitanArmOptions o;
  o.force_noise_n = 0.0;
  o.moment_noise_nm = 0.0;
  const Eigen::Vector3d q0(0.0, 0.5, -1.0);
  sim::TitanArm arm(o, q0);
  // At rest: the base carries the arm's 77 kg, nothing else.
  CHECK(arm.base_sensor().force.z() == Approx(-77.0 * 9.81).epsilon(1e-12));
  CHECK(arm.base_sensor().force.head<2>().norm() < 1e-9);
  // The actuators linearize to the plant they were built from, at the arm's own inertia.
  const auto M = arm.arm().mass_matrix(o.reference_posture);
  for (int i = 0; i < 3; ++i) {
    const auto& a = arm.actuators()[static_cast<std::size_t>(i)];
    CHECK(a.inertia == Approx(M(i, i)));
    const auto l = sim::linearization(a);
    CHECK(l.num()[0] / l.den()[1] == Approx(0.0005311).epsilon(1e-9));
    CHECK(a.stiction_nm == Approx(0.15 * o.capacity_nm[static_cast<std::size_t>(i)]));
  }
  // A command too small to break stiction moves nothing for a while; a large one does.
  sim::TitanArm held(o, q0);
  for (int k = 0; k < 20; ++k) held.step({0.0, 0.0, 0.0});
  CHECK(held.q() == q0);
  sim::TitanArm pushed(o, q0);
  for (int k = 0; k < 100; ++k) pushed.step({0.0, 0.0, 200.0});
  CHECK(pushed.q()(2) > q0(2) + 0.01);
  // With a payload, the base carries it too.
  sim::TitanArmOptions heavy = o;
  heavy.payload_n = 210.0;
  CHECK(sim::TitanArm(heavy, q0).base_sensor().force.z() == Approx(-77.0 * 9.81 - 210.0).epsilon(1e-12));
}

TEST_CASE("Titan II arm: a PI position loop settles the elbow on a 1 deg step", "[sim][titan]") {
  sim::TitanArmOptions o;
  const Eigen::Vector3d q0(0.0, 0.5, -1.0);
  sim::TitanArm arm(o, q0);
  const std::array<double, 3> target{q0(0), q0(1), q0(2) + M_PI / 180.0};
  std::array<double, 3> integral{};
  for (int k = 0; k < static_cast<int>(10.0 / o.control_period_s); ++k) {
    const auto q = arm.resolver();
    std::array<double, 3> u{};
    for (int i = 0; i < 3; ++i) {
      const double e = target[static_cast<std::size_t>(i)] - q[static_cast<std::size_t>(i)];
      integral[static_cast<std::size_t>(i)] += e * o.control_period_s;
      u[static_cast<std::size_t>(i)] = 20000.0 * e + 20000.0 * integral[static_cast<std::size_t>(i)];
    }
    arm.step(u);
  }
  // The held joints within two resolver counts; the elbow most of the way (the 1 deg step is
  // 11.5 counts): stiction stops it short, and the integral creeps on, the PI behaviour the
  // seed's Fig. 4 shows.
  for (int i = 0; i < 3; ++i) {
    const double err = (arm.q()(i) - target[static_cast<std::size_t>(i)]) / o.resolver_count_rad;
    INFO("joint " << i + 1 << ": " << err << " counts");
    CHECK(std::abs(err) < (i == 2 ? 0.25 * 11.5 : 2.0));
  }
}
