// Rigid-body dynamics of a serial arm of revolute joints in standard Denavit-Hartenberg form
// (runtime/base_sensor.hpp's DhLink): the recursive Newton-Euler algorithm, in base-frame
// coordinates, with gravity entered as an upward acceleration of the base (a_0 = -g):
//   forward, i = 1..N:  w_i = w_{i-1} + qd_i z_{i-1},
//                       al_i = al_{i-1} + qdd_i z_{i-1} + w_{i-1} x qd_i z_{i-1},
//                       a_i = a_{i-1} + al_i x r_i + w_i x (w_i x r_i),   r_i = O_i - O_{i-1}
//                       ac_i = a_i + al_i x p_i + w_i x (w_i x p_i),      p_i = c_i - O_i
//   backward, i = N..1: f_i = f_{i+1} + m_i ac_i
//                       n_i = n_{i+1} + r_i x f_{i+1} + (c_i - O_{i-1}) x m_i ac_i
//                             + I_i al_i + w_i x I_i w_i                  (moments about O_{i-1})
//                       tau_i = z_{i-1} . n_i
// with f_{N+1}, n_{N+1} minus the wrench the environment applies at the tip (a payload's weight,
// a contact). (f_1, n_1) is what the base applies to link 1; the arm applies the opposite to its
// base, which a sensor there measures. The mass matrix comes column by column from the same
// recursion without gravity and velocity.
#pragma once

#include <Eigen/Dense>
#include <array>

#include "loopsmith/runtime/base_sensor.hpp"

namespace loopsmith::sim {

struct LinkInertia {
  double mass = 0.0;                                      ///< Unit: [kg]
  Eigen::Vector3d com = Eigen::Vector3d::Zero();          ///< in the link's own frame i. Unit: [m]
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();      ///< about the COM, frame i. Unit: [kg m^2]
};

template <int N>
class SerialArm {
 public:
  using Vec = Eigen::Matrix<double, N, 1>;
  using Mat = Eigen::Matrix<double, N, N>;

  SerialArm(const std::array<runtime::DhLink, N>& links, const std::array<LinkInertia, N>& bodies,
            const Eigen::Vector3d& gravity = Eigen::Vector3d(0.0, 0.0, -9.81))
      : links_(links), bodies_(bodies), g_(gravity) {}

  /// Joint torques for the motion, and (optionally) the wrench the arm applies to its base at
  /// `sensor` (base frame). tip: the wrench the environment applies at O_N.
  Vec inverse_dynamics(const Vec& q, const Vec& qd, const Vec& qdd, const runtime::Wrench& tip = {},
                       runtime::Wrench* base = nullptr, const Eigen::Vector3d& sensor = Eigen::Vector3d::Zero(),
                       bool with_gravity = true) const {
    std::array<Eigen::Matrix3d, N + 1> R;
    std::array<Eigen::Vector3d, N + 1> O;
    R[0].setIdentity();
    O[0].setZero();
    for (int i = 0; i < N; ++i) {
      const auto k = static_cast<std::size_t>(i);
      R[k + 1] = R[k];
      O[k + 1] = O[k];
      runtime::dh_advance(links_[k], q(i), R[k + 1], O[k + 1]);
    }
    std::array<Eigen::Vector3d, N + 1> w, al, a;
    std::array<Eigen::Vector3d, N> ac, c;
    w[0].setZero();
    al[0].setZero();
    a[0] = with_gravity ? Eigen::Vector3d(-g_) : Eigen::Vector3d::Zero();
    for (int i = 1; i <= N; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const Eigen::Vector3d z = R[k - 1].col(2);
      w[k] = w[k - 1] + qd(i - 1) * z;
      al[k] = al[k - 1] + qdd(i - 1) * z + w[k - 1].cross(qd(i - 1) * z);
      const Eigen::Vector3d r = O[k] - O[k - 1];
      a[k] = a[k - 1] + al[k].cross(r) + w[k].cross(w[k].cross(r));
      c[k - 1] = O[k] + R[k] * bodies_[k - 1].com;
      const Eigen::Vector3d p = c[k - 1] - O[k];
      ac[k - 1] = a[k] + al[k].cross(p) + w[k].cross(w[k].cross(p));
    }
    Eigen::Vector3d f = -tip.force, n = -tip.moment;  // what link N applies beyond the tip
    Vec tau;
    for (int i = N; i >= 1; --i) {
      const auto k = static_cast<std::size_t>(i);
      const auto& b = bodies_[k - 1];
      const Eigen::Matrix3d I = R[k] * b.inertia * R[k].transpose();
      const Eigen::Vector3d r = O[k] - O[k - 1];
      const Eigen::Vector3d fm = b.mass * ac[k - 1];
      n = n + r.cross(f) + (c[k - 1] - O[k - 1]).cross(fm) + I * al[k] + w[k].cross(I * w[k]);
      f = f + fm;
      tau(i - 1) = R[k - 1].col(2).dot(n);
    }
    if (base) {
      base->force = -f;
      base->moment = -n + (O[0] - sensor).cross(-f);
    }
    return tau;
  }

  Mat mass_matrix(const Vec& q) const {
    Mat M;
    const Vec zero = Vec::Zero();
    const runtime::Wrench none{};
    const Eigen::Vector3d origin = Eigen::Vector3d::Zero();
    for (int j = 0; j < N; ++j) M.col(j) = inverse_dynamics(q, zero, Vec::Unit(j), none, nullptr, origin, false);
    return M;
  }

  const std::array<runtime::DhLink, N>& links() const { return links_; }

 private:
  std::array<runtime::DhLink, N> links_;
  std::array<LinkInertia, N> bodies_;
  Eigen::Vector3d g_;
};

}  // namespace loopsmith::sim
