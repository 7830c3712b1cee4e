// Joint torques from a six-axis force/torque sensor under the arm's base ([MFBS] Eqs. 6-7,
// 10): with the dynamic wrenches of slow, fine motion neglected, the wrench link i passes to
// link i+1 is minus the base wrench, so the torque of joint i+1 is its projection
//     tau_{i+1} = -z_i . M_base^{O_i},   M_base^{O_i} = M_base + (O_s - O_i) x F_base      (Eq. 6)
// with z_i, O_i the axis and origin of frame i (standard Denavit-Hartenberg: joint i+1 turns
// about z_i), O_s the sensor's origin, and the base wrench (F, M) the one the arm exerts on its
// sensor, in the base frame. Stacked, tau = A(q) W_base (Eq. 7).
//
// For fine motion the gravity wrench is taken as its value at the start of the motion and
// subtracted (W_base - W_gravity): what is left are the torques the joints pass on for the
// payload, the contact and the motion, which the base-sensor controller regulates.
//
// Titan II closed form (joints 1-3). Eq. 10 of [MFBS] is garbled in transcription; derived
// here from Eq. 6 with the frames of titan_ii_links(): z0 vertical, alpha_1 = 90 deg,
// z1 = z2 = (s1, -c1, 0), O1 = O0 = O_s, O2 = O1 + a2 (c1 c2, s1 c2, s2):
//     tau_1 = -M_z
//     tau_2 = -s1 M_x + c1 M_y
//     tau_3 = -s1 M_x + c1 M_y + a2 (-c1 s2 F_x - s1 s2 F_y + c2 F_z)
// (z1 x x2 = y2 = (-c1 s2, -s1 s2, c2)): only a2 is needed, as [MFBS] says. A test checks it
// against the general form.
// Real-time: fixed sizes, no allocation, noexcept.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <numbers>

namespace loopsmith::runtime {

/// One revolute joint in standard Denavit-Hartenberg form: frame i from frame i-1 by
/// Rot_z(theta_i + theta_offset) Trans_z(d) Trans_x(a) Rot_x(alpha).
struct DhLink {
  double a = 0.0;             ///< Unit: [m]
  double alpha = 0.0;         ///< Unit: [rad]
  double d = 0.0;             ///< Unit: [m]
  double theta_offset = 0.0;  ///< Unit: [rad]
};

/// Frame i-1 (R, o in the base frame) advanced to frame i by link i at joint angle q.
inline void dh_advance(const DhLink& l, double q, Eigen::Matrix3d& R, Eigen::Vector3d& o) noexcept {
  const double th = q + l.theta_offset;
  const double ct = std::cos(th), st = std::sin(th), ca = std::cos(l.alpha), sa = std::sin(l.alpha);
  Eigen::Matrix3d Rk;
  Rk << ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0.0, sa, ca;
  o += R * Eigen::Vector3d(l.a * ct, l.a * st, l.d);
  R = R * Rk;
}

/// Base wrench (what the arm exerts on its sensor), at the sensor origin, in the base frame.
struct Wrench {
  Eigen::Vector3d force = Eigen::Vector3d::Zero();   ///< Unit: [N]
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();  ///< Unit: [Nm]
  Wrench operator-(const Wrench& o) const { return {force - o.force, moment - o.moment}; }
};

template <int N>
class BaseSensorEstimator {
 public:
  /// sensor_origin: the sensor's origin in the base frame 0. Unit: [m]
  explicit BaseSensorEstimator(const std::array<DhLink, N>& links,
                               const Eigen::Vector3d& sensor_origin = Eigen::Vector3d::Zero())
      : links_(links), sensor_(sensor_origin) {}

  /// Frame i (i = 0..N) in the base frame: rotation and origin.
  void frame(const std::array<double, N>& q, int i, Eigen::Matrix3d& R, Eigen::Vector3d& o) const noexcept {
    R.setIdentity();
    o.setZero();
    for (int k = 0; k < i; ++k) {
      dh_advance(links_[static_cast<std::size_t>(k)], q[static_cast<std::size_t>(k)], R, o);
    }
  }

  /// Eq. 6 for every joint: tau[i] for joint i+1.
  void estimate(const std::array<double, N>& q, const Wrench& w, std::array<double, N>& tau) const noexcept {
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    Eigen::Vector3d o = Eigen::Vector3d::Zero();
    for (int i = 0; i < N; ++i) {
      // Frame i: z_i is R's third column, O_i is o.
      const Eigen::Vector3d M = w.moment + (sensor_ - o).cross(w.force);
      tau[static_cast<std::size_t>(i)] = -R.col(2).dot(M);
      dh_advance(links_[static_cast<std::size_t>(i)], q[static_cast<std::size_t>(i)], R, o);
    }
  }

  /// A(q) of Eq. 7: tau = A [F; M].
  Eigen::Matrix<double, N, 6> matrix(const std::array<double, N>& q) const noexcept {
    Eigen::Matrix<double, N, 6> A;
    for (int c = 0; c < 6; ++c) {
      Wrench e;
      (c < 3 ? e.force : e.moment)[c % 3] = 1.0;
      std::array<double, N> tau{};
      estimate(q, e, tau);
      for (int r = 0; r < N; ++r) A(r, c) = tau[static_cast<std::size_t>(r)];
    }
    return A;
  }

 private:
  std::array<DhLink, N> links_;
  Eigen::Vector3d sensor_;
};

/// The Titan II's first three joints ([HDTS] section 2.2: links of 33.5 and 19 in): base
/// yaw about the vertical, shoulder and elbow pitch about parallel horizontal axes.
inline std::array<DhLink, 3> titan_ii_links() {
  constexpr double kIn = 0.0254;
  return {DhLink{0.0, std::numbers::pi / 2, 0.0, 0.0}, DhLink{33.5 * kIn, 0.0, 0.0, 0.0}, DhLink{19.0 * kIn, 0.0, 0.0, 0.0}};
}

/// The closed form above for the Titan II's joints 1-3 (sensor origin at O0). Unit: [Nm]
inline std::array<double, 3> titan_ii_torques(double q1, double q2, double a2, const Wrench& w) noexcept {
  const double s1 = std::sin(q1), c1 = std::cos(q1), s2 = std::sin(q2), c2 = std::cos(q2);
  const Eigen::Vector3d& F = w.force;
  const Eigen::Vector3d& M = w.moment;
  const double t2 = -s1 * M.x() + c1 * M.y();
  return {-M.z(), t2, t2 + a2 * (-c1 * s2 * F.x() - s1 * s2 * F.y() + c2 * F.z())};
}

}  // namespace loopsmith::runtime
