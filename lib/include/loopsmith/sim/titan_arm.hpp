// The Schilling Titan II's first three joints as a simulated hydraulic arm ([MFBS]'s test bed):
// base yaw, shoulder and elbow pitch (parallel axes), links of 33.5 and 19 in ([HDTS],
// section 2.2) and a wrist and tool reaching 1.9 m, 77 kg in all; the six-axis base sensor
// under joint 1; a hydraulic actuator at each joint (sim/hydraulic_joint.hpp) with friction that
// sticks and slips; resolver quantization; a 7 ms control period.
//
// Rigid body: sim/serial_arm.hpp (Newton-Euler), its mass matrix and gravity/Coriolis terms
// refreshed every control period (the motions are slow), the hydraulics and friction integrated
// in 1 ms substeps (semi-implicit Euler; the oil column's 36 rad/s is far below 1 kHz).
// Friction per joint: slipping, tau_c sign(w) + b w; stuck joints keep qdd = 0 while the
// torque that would hold them is within tau_s (Karnopp, solved jointly for the three).
//
// Each joint's actuator is built from a plant (Table 1's plant 1 by default, the elbow's) with
// sim::from_plant, at its torque capacity, the joint's own inertia at the reference posture
// taken from the arm (so the oil's effective bulk modulus follows), 15 % stiction and 10 %
// Coulomb friction of capacity (the defaults; joint 3 carries 1200 Nm).
#pragma once

#include <array>
#include <cstdint>
#include <random>
#include <utility>

#include "loopsmith/lti/transfer_function.hpp"
#include "loopsmith/units.hpp"
#include "loopsmith/runtime/base_sensor.hpp"
#include "loopsmith/sim/hydraulic_joint.hpp"
#include "loopsmith/sim/serial_arm.hpp"

namespace loopsmith::sim {

struct TitanArmOptions {
  double control_period_s = 0.007;                ///< Unit: [s]
  double substep_s = 0.001;                       ///< Unit: [s]
  /// The resolver's count as [MFBS] section 4 gives it (0.087 deg: the 12-bit resolver's 0.0879 deg,
  /// rounded in the paper; kept as printed). Unit: [rad]
  double resolver_count_rad = 0.087 * kRadPerDeg;
  double force_noise_n = 0.5;                     ///< base sensor noise, std. Unit: [N]
  double moment_noise_nm = 0.2;                   ///< Unit: [Nm]
  std::uint64_t seed = 1;
  double payload_n = 0.0;                         ///< weight at the tool point. Unit: [N]
  double tool_length_m = 0.57;                    ///< tool point beyond the forearm's end. Unit: [m]
  std::array<double, 3> capacity_nm = {1800.0, 2400.0, 1200.0};  ///< D P_s a joint. Unit: [Nm]
  double stiction_fraction = 0.15;
  double coulomb_fraction = 0.10;
  /// The plant each joint's actuator is built from (position over counts).
  lti::TransferFunction plant{lti::Polynomial{0.0005311}, lti::Polynomial{0.0007501, 0.01935, 1.0, 0.0}};
  Eigen::Vector3d reference_posture{0.0, 0.5, -1.0};  ///< where the inertias are taken. Unit: [rad]
};

class TitanArm {
 public:
  TitanArm(const TitanArmOptions& o, const Eigen::Vector3d& q0);
  /// Holds the commands for one control period. Unit: [counts]
  void step(const std::array<double, 3>& u_counts);
  /// The resolver readings. Unit: [rad]
  std::array<double, 3> resolver() const;
  /// The base sensor's reading: the wrench the arm applies to it, with noise. Unit: [N], [Nm]
  runtime::Wrench base_sensor() const { return measured_; }
  const Eigen::Vector3d& q() const { return q_; }
  const Eigen::Vector3d& qd() const { return qd_; }
  /// Load pressures of the actuators. Unit: [Pa]
  const Eigen::Vector3d& pressure() const { return p_; }
  double time() const { return t_; }
  const std::array<HydraulicJointParams, 3>& actuators() const { return act_; }
  const SerialArm<3>& arm() const { return arm_; }
  /// Forward kinematics of the tool point. Unit: [m]
  Eigen::Vector3d tool_point(const Eigen::Vector3d& q) const;

 private:
  runtime::Wrench tip_wrench(const Eigen::Vector3d& q) const;
  std::pair<Eigen::Vector3d, Eigen::Vector3d> tool_offset(const Eigen::Vector3d& q) const;
  TitanArmOptions o_;
  SerialArm<3> arm_;
  std::array<HydraulicJointParams, 3> act_;
  Eigen::Vector3d q_, qd_, qdd_ = Eigen::Vector3d::Zero(), p_ = Eigen::Vector3d::Zero();
  std::array<bool, 3> stuck_{true, true, true};
  double t_ = 0.0;
  runtime::Wrench measured_;
  mutable std::mt19937_64 gen_;
};

/// The Titan II's links as rigid bodies (77 kg with the base yaw housing): upper arm 25 kg,
/// forearm, wrist and tool 30 kg reaching 0.57 m beyond the forearm, base yaw link 22 kg.
std::array<LinkInertia, 3> titan_ii_bodies();

}  // namespace loopsmith::sim
