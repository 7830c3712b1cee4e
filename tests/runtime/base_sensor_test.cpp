// The base-sensor torque estimate (Eq. 6) against the statics of the arm, worked independently:
// homogeneous DH transforms, loads summed on the distal links, the Jacobian transpose.
#include <catch2/catch.hpp>
#include <random>

#include "loopsmith/runtime/base_sensor.hpp"

using namespace loopsmith::runtime;
using Eigen::Matrix4d;
using Eigen::Vector3d;

namespace {

// Frame k (k = 0..N) by 4x4 homogeneous transforms: a second route to the frames.
template <int N>
std::array<Matrix4d, N + 1> frames(const std::array<DhLink, N>& links, const std::array<double, N>& q) {
  std::array<Matrix4d, N + 1> T;
  T[0].setIdentity();
  for (int k = 0; k < N; ++k) {
    const auto& l = links[static_cast<std::size_t>(k)];
    const double th = q[static_cast<std::size_t>(k)] + l.theta_offset;
    Matrix4d rz = Matrix4d::Identity(), tz = Matrix4d::Identity(), tx = Matrix4d::Identity(), rx = Matrix4d::Identity();
    rz.topLeftCorner<2, 2>() << std::cos(th), -std::sin(th), std::sin(th), std::cos(th);
    tz(2, 3) = l.d;
    tx(0, 3) = l.a;
    rx.block<2, 2>(1, 1) << std::cos(l.alpha), -std::sin(l.alpha), std::sin(l.alpha), std::cos(l.alpha);
    T[static_cast<std::size_t>(k) + 1] = T[static_cast<std::size_t>(k)] * rz * tz * tx * rx;
  }
  return T;
}

struct Loads {
  std::vector<double> mass;       // link k + 1
  std::vector<Vector3d> com;      // in frame k + 1
  Vector3d tip_force, tip_moment;  // at O_N, base frame
};

template <int N>
void check_arm(const std::array<DhLink, N>& links, std::mt19937_64& gen, int trials) {
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const Vector3d g(0.0, 0.0, -9.81);
  for (int t = 0; t < trials; ++t) {
    std::array<double, N> q;
    for (auto& v : q) v = 3.0 * U(gen);
    const Vector3d sensor(0.1 * U(gen), 0.1 * U(gen), -0.2 + 0.05 * U(gen));
    Loads L;
    for (int k = 0; k < N; ++k) {
      L.mass.push_back(5.0 + 20.0 * (1.0 + U(gen)));
      L.com.emplace_back(0.3 * U(gen), 0.3 * U(gen), 0.3 * U(gen));
    }
    L.tip_force = Vector3d(200 * U(gen), 200 * U(gen), 200 * U(gen));  // a 20 kg payload and contact
    L.tip_moment = Vector3d(20 * U(gen), 20 * U(gen), 20 * U(gen));
    const auto T = frames<N>(links, q);
    auto origin = [&](int k) { return Vector3d(T[static_cast<std::size_t>(k)].template block<3, 1>(0, 3)); };
    auto axis = [&](int k) { return Vector3d(T[static_cast<std::size_t>(k)].template block<3, 1>(0, 2)); };
    auto com_base = [&](int k) {  // COM of link k + 1 in the base frame
      const Eigen::Vector4d h = T[static_cast<std::size_t>(k) + 1] * L.com[static_cast<std::size_t>(k)].homogeneous();
      return Vector3d(h.x(), h.y(), h.z());
    };
    const Vector3d tip = origin(N);
    // What the arm exerts on its sensor (the arm at rest: every external load), and the
    // gravity part alone (the reading at the start of a fine motion, without the payload).
    Wrench base, gravity;
    for (int k = 0; k < N; ++k) {
      const Vector3d f = L.mass[static_cast<std::size_t>(k)] * g;
      gravity.force += f;
      gravity.moment += (com_base(k) - sensor).cross(f);
    }
    base = gravity;
    base.force += L.tip_force;
    base.moment += (tip - sensor).cross(L.tip_force) + L.tip_moment;
    // The torques the joints pass on: statics of links i+1..N about O_i, along z_i.
    std::array<double, N> transmitted{}, transmitted_tip{};
    for (int i = 0; i < N; ++i) {
      Vector3d m = (tip - origin(i)).cross(L.tip_force) + L.tip_moment;
      transmitted_tip[static_cast<std::size_t>(i)] = -axis(i).dot(m);
      for (int k = i; k < N; ++k) m += (com_base(k) - origin(i)).cross(L.mass[static_cast<std::size_t>(k)] * g);
      transmitted[static_cast<std::size_t>(i)] = -axis(i).dot(m);
    }
    // Jacobian transpose for the tip wrench: tau_i = -[z_i x (O_N - O_i); z_i] . [F; M].
    std::array<double, N> jt{};
    for (int i = 0; i < N; ++i)
      jt[static_cast<std::size_t>(i)] =
          -(axis(i).cross(tip - origin(i)).dot(L.tip_force) + axis(i).dot(L.tip_moment));

    const BaseSensorEstimator<N> est(links, sensor);
    std::array<double, N> tau{};
    est.estimate(q, base - gravity, tau);
    double scale = 0.0;
    for (int i = 0; i < N; ++i) scale = std::max(scale, std::abs(transmitted_tip[static_cast<std::size_t>(i)]));
    for (int i = 0; i < N; ++i) {
      INFO("trial " << t << ", joint " << i + 1);
      CHECK(std::abs(tau[static_cast<std::size_t>(i)] - transmitted_tip[static_cast<std::size_t>(i)]) <= 1e-9 * scale);
      CHECK(std::abs(jt[static_cast<std::size_t>(i)] - transmitted_tip[static_cast<std::size_t>(i)]) <= 1e-9 * scale);
    }
    // The whole reading, gravity and all: the first joint's axis is the base's, so its estimate
    // is the full transmitted torque (the rest carry the proximal links' weight besides).
    est.estimate(q, base, tau);
    CHECK(std::abs(tau[0] - transmitted[0]) <= 1e-9 * std::max(1.0, std::abs(transmitted[0])));
    // A(q) W = the estimate.
    const auto A = est.matrix(q);
    Eigen::Matrix<double, 6, 1> W;
    W << base.force, base.moment;
    const Eigen::Matrix<double, N, 1> tA = A * W;
    for (int i = 0; i < N; ++i) CHECK(tA(i) == Approx(tau[static_cast<std::size_t>(i)]).epsilon(1e-12).margin(1e-9));
  }
}

}  // namespace

TEST_CASE("Eq. 6: base-sensor torques equal the torques the joints transmit, random arms", "[runtime][base_sensor]") {
  std::mt19937_64 gen(2026);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int arm = 0; arm < 10; ++arm) {
    std::array<DhLink, 6> links;
    for (auto& l : links) l = {0.5 * U(gen), 3.0 * U(gen), 0.4 * U(gen), U(gen)};
    check_arm<6>(links, gen, 20);
  }
  // A vertical first axis (z0 up), like the Titan II's.
  std::array<DhLink, 3> titan = titan_ii_links();
  check_arm<3>(titan, gen, 50);
}

TEST_CASE("the Titan II closed form agrees with the general estimate", "[runtime][base_sensor]") {
  std::mt19937_64 gen(7);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const auto links = titan_ii_links();
  const BaseSensorEstimator<3> est(links);
  for (int t = 0; t < 1000; ++t) {
    const std::array<double, 3> q{3 * U(gen), 3 * U(gen), 3 * U(gen)};
    Wrench w{{500 * U(gen), 500 * U(gen), 800 * U(gen)}, {300 * U(gen), 300 * U(gen), 300 * U(gen)}};
    std::array<double, 3> tau{};
    est.estimate(q, w, tau);
    const auto closed = titan_ii_torques(q[0], q[1], links[1].a, w);
    for (int i = 0; i < 3; ++i) CHECK(closed[static_cast<std::size_t>(i)] == Approx(tau[static_cast<std::size_t>(i)]).margin(1e-9));
    // Joint 3's torque does not depend on q3: the estimate needs only a2, as [MFBS] says.
    std::array<double, 3> q_other = q;
    q_other[2] += 1.0;
    std::array<double, 3> tau_other{};
    est.estimate(q_other, w, tau_other);
    CHECK(tau_other[2] == Approx(tau[2]).margin(1e-9));
  }
}
