#include "loopsmith/sim/titan_arm.hpp"

#include "loopsmith/runtime/hardware.hpp"

#include <algorithm>
#include <cmath>

namespace loopsmith::sim {

std::array<LinkInertia, 3> titan_ii_bodies() {
  std::array<LinkInertia, 3> b;
  // Link 1 turns about the vertical with the shoulder housing: its COM on the axis.
  b[0] = {22.0, Eigen::Vector3d(0.0, 0.0, 0.0), Eigen::Vector3d(0.6, 0.6, 0.4).asDiagonal()};
  // Upper arm, 0.851 m, frame 2 at the elbow: COM half way back, a rod's inertia.
  b[1] = {25.0, Eigen::Vector3d(-0.4255, 0.0, 0.0), Eigen::Vector3d(0.05, 1.51, 1.51).asDiagonal()};
  // Forearm (0.483 m), wrist and tool (0.57 m beyond), frame 3 at the forearm's end: COM
  // 0.45 m from the elbow.
  b[2] = {30.0, Eigen::Vector3d(0.45 - 0.4826, 0.0, 0.0), Eigen::Vector3d(0.05, 2.76, 2.76).asDiagonal()};
  return b;
}

TitanArm::TitanArm(const TitanArmOptions& o, const Eigen::Vector3d& q0)
    : o_(o), arm_(runtime::titan_ii_links(), titan_ii_bodies()), q_(q0), qd_(Eigen::Vector3d::Zero()), gen_(o.seed) {
  const auto M = arm_.mass_matrix(o.reference_posture);
  for (int i = 0; i < 3; ++i) {
    FromPlantOptions fo;
    fo.torque_capacity_nm = o.capacity_nm[static_cast<std::size_t>(i)];
    fo.inertia = M(i, i);
    fo.stiction_fraction = o.stiction_fraction;
    fo.coulomb_fraction = o.coulomb_fraction;
    act_[static_cast<std::size_t>(i)] = from_plant(o.plant, fo);
  }
  // Start at rest holding gravity: the load pressures that balance it.
  const Eigen::Vector3d g = arm_.inverse_dynamics(q_, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), tip_wrench(q_));
  for (int i = 0; i < 3; ++i) p_(i) = g(i) / act_[static_cast<std::size_t>(i)].displacement_m3_rad;
  arm_.inverse_dynamics(q_, qd_, qdd_, tip_wrench(q_), &measured_);
}

// Frame 3's origin and the tool point's offset from it, in the base frame.
std::pair<Eigen::Vector3d, Eigen::Vector3d> TitanArm::tool_offset(const Eigen::Vector3d& q) const {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d O = Eigen::Vector3d::Zero();
  for (int i = 0; i < 3; ++i) runtime::dh_advance(arm_.links()[static_cast<std::size_t>(i)], q(i), R, O);
  return {O, R * Eigen::Vector3d(o_.tool_length_m, 0.0, 0.0)};
}

runtime::Wrench TitanArm::tip_wrench(const Eigen::Vector3d& q) const {
  // The payload's weight at the tool point, as a wrench at O3.
  if (o_.payload_n == 0.0) return {};
  const Eigen::Vector3d F(0.0, 0.0, -o_.payload_n);
  return {F, tool_offset(q).second.cross(F)};
}

Eigen::Vector3d TitanArm::tool_point(const Eigen::Vector3d& q) const {
  const auto [O, r] = tool_offset(q);
  return O + r;
}

void TitanArm::step(const std::array<double, 3>& u_in) {
  // Rigid-body terms for this period.
  const runtime::Wrench tip = tip_wrench(q_);
  const Eigen::Matrix3d M = arm_.mass_matrix(q_);
  const Eigen::Vector3d bias = arm_.inverse_dynamics(q_, qd_, Eigen::Vector3d::Zero(), tip);
  const int n = std::max(1, static_cast<int>(std::lround(o_.control_period_s / o_.substep_s)));
  const double h = o_.control_period_s / n;
  std::array<double, 3> u{};
  for (int i = 0; i < 3; ++i) u[static_cast<std::size_t>(i)] = runtime::dac_output(u_in[static_cast<std::size_t>(i)]);
  for (int s = 0; s < n; ++s) {
    Eigen::Vector3d ta, tf_slip;
    for (int i = 0; i < 3; ++i) {
      const auto& a = act_[static_cast<std::size_t>(i)];
      ta(i) = a.displacement_m3_rad * p_(i);
      const double sg = qd_(i) > 0 ? 1.0 : qd_(i) < 0 ? -1.0 : 0.0;
      tf_slip(i) = a.coulomb_nm * sg + a.viscous * qd_(i);
    }
    const Eigen::Vector3d drive = ta - bias;
    // Karnopp, jointly: stuck joints keep qdd = 0 while the friction that holds them is within
    // stiction; a joint starting to slip does so against Coulomb friction in the drive's sense.
    Eigen::Vector3d qdd = Eigen::Vector3d::Zero(), tf = tf_slip;
    for (int pass = 0; pass < 4; ++pass) {
      std::array<int, 3> free{};
      int nf = 0;
      for (int i = 0; i < 3; ++i)
        if (!stuck_[static_cast<std::size_t>(i)]) free[static_cast<std::size_t>(nf++)] = i;
      for (int i = 0; i < 3; ++i)
        if (!stuck_[static_cast<std::size_t>(i)] && qd_(i) == 0.0)
          tf(i) = act_[static_cast<std::size_t>(i)].coulomb_nm * (drive(i) > 0 ? 1.0 : -1.0);
      qdd.setZero();
      if (nf > 0) {
        Eigen::MatrixXd Mff(nf, nf);
        Eigen::VectorXd rhs(nf);
        for (int a = 0; a < nf; ++a) {
          rhs(a) = drive(free[static_cast<std::size_t>(a)]) - tf(free[static_cast<std::size_t>(a)]);
          for (int b = 0; b < nf; ++b) Mff(a, b) = M(free[static_cast<std::size_t>(a)], free[static_cast<std::size_t>(b)]);
        }
        const Eigen::VectorXd x = Mff.ldlt().solve(rhs);
        for (int a = 0; a < nf; ++a) qdd(free[static_cast<std::size_t>(a)]) = x(a);
      }
      bool changed = false;
      for (int i = 0; i < 3; ++i) {
        if (!stuck_[static_cast<std::size_t>(i)]) continue;
        const double hold = drive(i) - M.row(i).dot(qdd);  // friction torque needed to hold it
        if (std::abs(hold) > act_[static_cast<std::size_t>(i)].stiction_nm) {
          stuck_[static_cast<std::size_t>(i)] = false;
          changed = true;
        }
      }
      if (!changed) break;
    }
    for (int i = 0; i < 3; ++i) {
      const auto& a = act_[static_cast<std::size_t>(i)];
      const double c = a.volume_m3 / (4.0 * a.bulk_modulus_pa);
      const double ui = u[static_cast<std::size_t>(i)];
      const double drop = std::max(a.supply_pressure_pa - (ui >= 0.0 ? p_(i) : -p_(i)), 0.0);
      const double q_flow = a.valve_gain * ui * std::sqrt(drop);
      if (stuck_[static_cast<std::size_t>(i)]) {
        qd_(i) = 0.0;
      } else {
        const double before = qd_(i);
        qd_(i) += h * qdd(i);
        if (before != 0.0 && (before > 0) != (qd_(i) > 0)) {  // through zero: it may stick
          qd_(i) = 0.0;
          stuck_[static_cast<std::size_t>(i)] = true;
        }
      }
      q_(i) += h * qd_(i);
      // Pressure, semi-implicit in the leakage.
      p_(i) = (p_(i) + h / c * (q_flow - a.displacement_m3_rad * qd_(i))) / (1.0 + h * a.leakage / c);
    }
    qdd_ = qdd;
    t_ += h;
  }
  arm_.inverse_dynamics(q_, qd_, qdd_, tip_wrench(q_), &measured_);
  std::normal_distribution<double> N01(0.0, 1.0);
  for (int k = 0; k < 3; ++k) {
    measured_.force(k) += o_.force_noise_n * N01(gen_);
    measured_.moment(k) += o_.moment_noise_nm * N01(gen_);
  }
}

std::array<double, 3> TitanArm::resolver() const {
  std::array<double, 3> r{};
  for (int i = 0; i < 3; ++i)
    r[static_cast<std::size_t>(i)] = o_.resolver_count_rad > 0 ? o_.resolver_count_rad * std::round(q_(i) / o_.resolver_count_rad) : q_(i);
  return r;
}

}  // namespace loopsmith::sim
