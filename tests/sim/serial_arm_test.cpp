// Newton-Euler against closed forms (a pendulum, the planar two-link arm of the textbooks), the
// arm's statics, and the base-sensor estimate under slow motion.
#include <catch2/catch.hpp>
#include <random>

#include "loopsmith/sim/serial_arm.hpp"

using namespace loopsmith;
using Eigen::Vector3d;

TEST_CASE("Newton-Euler: the planar two-link arm's closed form", "[sim][arm]") {
  // Links along x_i, lengths l1, l2, point masses at the ends (and a rod inertia about the COM).
  const double l1 = 0.85, l2 = 0.48, m1 = 20.0, m2 = 12.0, I1 = 0.3, I2 = 0.2;
  std::array<runtime::DhLink, 2> links{runtime::DhLink{l1, 0, 0, 0}, runtime::DhLink{l2, 0, 0, 0}};
  std::array<sim::LinkInertia, 2> bodies;
  bodies[0] = {m1, Vector3d(-l1 / 2, 0, 0), Eigen::Vector3d(0, I1, I1).asDiagonal()};
  bodies[1] = {m2, Vector3d(-l2 / 2, 0, 0), Eigen::Vector3d(0, I2, I2).asDiagonal()};
  // Gravity along -y of the base (the arm's plane is x-y).
  const sim::SerialArm<2> arm(links, bodies, Vector3d(0, -9.81, 0));
  std::mt19937_64 gen(3);
  std::uniform_real_distribution<double> U(-2, 2);
  for (int t = 0; t < 50; ++t) {
    Eigen::Vector2d q(U(gen), U(gen)), qd(U(gen), U(gen)), qdd(U(gen), U(gen));
    const double c1 = l1 / 2, c2 = l2 / 2, cq2 = std::cos(q(1)), sq2 = std::sin(q(1));
    // Spong, Hutchinson, Vidyasagar (7.83)-(7.86): planar elbow manipulator.
    const double d11 = m1 * c1 * c1 + m2 * (l1 * l1 + c2 * c2 + 2 * l1 * c2 * cq2) + I1 + I2;
    const double d12 = m2 * (c2 * c2 + l1 * c2 * cq2) + I2;
    const double d22 = m2 * c2 * c2 + I2;
    const double h = -m2 * l1 * c2 * sq2;
    const double g1 = (m1 * c1 + m2 * l1) * 9.81 * std::cos(q(0)) + m2 * c2 * 9.81 * std::cos(q(0) + q(1));
    const double g2 = m2 * c2 * 9.81 * std::cos(q(0) + q(1));
    const double tau1 = d11 * qdd(0) + d12 * qdd(1) + h * qd(1) * qd(1) + 2 * h * qd(0) * qd(1) + g1;
    const double tau2 = d12 * qdd(0) + d22 * qdd(1) - h * qd(0) * qd(0) + g2;
    const auto tau = arm.inverse_dynamics(q, qd, qdd);
    CHECK(tau(0) == Approx(tau1).epsilon(1e-10));
    CHECK(tau(1) == Approx(tau2).epsilon(1e-10));
    const auto M = arm.mass_matrix(q);
    CHECK(M(0, 0) == Approx(d11).epsilon(1e-12));
    CHECK(M(0, 1) == Approx(d12).epsilon(1e-12));
    CHECK(M(1, 0) == Approx(d12).epsilon(1e-12));
    CHECK(M(1, 1) == Approx(d22).epsilon(1e-12));
  }
}

TEST_CASE("at rest the base wrench is the loads', and Eq. 6 reads the joint torques", "[sim][arm]") {
  const auto links = runtime::titan_ii_links();
  std::array<sim::LinkInertia, 3> bodies;
  bodies[0] = {10.0, Vector3d(0, -0.1, 0), Eigen::Matrix3d::Identity() * 0.2};
  bodies[1] = {22.0, Vector3d(-0.42, 0, 0.05), Eigen::Vector3d(0.1, 1.3, 1.3).asDiagonal()};
  bodies[2] = {18.0, Vector3d(-0.1, 0, 0), Eigen::Vector3d(0.1, 0.8, 0.8).asDiagonal()};
  const sim::SerialArm<3> arm(links, bodies);
  const runtime::BaseSensorEstimator<3> est(links);
  std::mt19937_64 gen(5);
  std::uniform_real_distribution<double> U(-1.5, 1.5);
  for (int t = 0; t < 100; ++t) {
    const Eigen::Vector3d q(U(gen), U(gen), U(gen));
    const runtime::Wrench payload{Vector3d(0, 0, -210.0), Vector3d::Zero()};  // the 210 N payload
    runtime::Wrench w_loaded, w_empty;
    const auto tau = arm.inverse_dynamics(q, Vector3d::Zero(), Vector3d::Zero(), payload, &w_loaded);
    const auto tau0 = arm.inverse_dynamics(q, Vector3d::Zero(), Vector3d::Zero(), {}, &w_empty);
    // Total force: the weight of everything (77 kg arms have no other way to push the base).
    CHECK(w_loaded.force.z() == Approx(-9.81 * 50.0 - 210.0).epsilon(1e-12));
    std::array<double, 3> est_tau{};
    est.estimate({q(0), q(1), q(2)}, w_loaded - w_empty, est_tau);
    for (int i = 0; i < 3; ++i) CHECK(est_tau[static_cast<std::size_t>(i)] == Approx(tau(i) - tau0(i)).margin(1e-9));
  }
}
