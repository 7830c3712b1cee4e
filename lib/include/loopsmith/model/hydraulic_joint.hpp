// A hydraulic joint after [HDTS], Fig. 6: a servovalve feeding a rotary-equivalent actuator
// that moves the joint's inertia against gravity, payload and friction that sticks and slips.
//
//   valve       Q_L = K_v u sqrt(P_s - sign(u) P_L)            (the square-root pressure drop)
//   chambers    (V_t / (4 beta)) dP_L/dt = Q_L - D w - C_l P_L   (oil compliance, leakage)
//   joint       J dw/dt = D P_L - tau_f - tau_g(theta) + tau_ext, dtheta/dt = w
//   friction    slipping: tau_f = tau_c sign(w) + b w; sticking (|w| < w_stick) while the net
//               torque is within tau_s: w = 0 (Karnopp)
// u in DAC counts (clipped to the DAC's range, runtime/hardware.hpp), P_L the load pressure, D the
// displacement [m^3/rad].
//
// It sits in the model layer because two layers step it: the simulations (sim/hydraulic_joint.hpp
// builds one from a plant, sim/titan_arm.hpp an arm of them) and the identification that fits
// one to a log (ident/hydraulic_fit.hpp), which cannot tell J and D apart and steps the joint
// with both 1 (the pressure then an acceleration [rad/s^2], the torques too).
#pragma once

#include <functional>

namespace loopsmith::model {

struct HydraulicJointParams {
  double supply_pressure_pa = 20.7e6;    ///< P_s (3000 psi). Unit: [Pa]
  double displacement_m3_rad = 0.0;      ///< D. Unit: [m^3/rad]
  double bulk_modulus_pa = 2.0e8;        ///< beta, effective (oil, hoses, entrained air). Unit: [Pa]
  double volume_m3 = 1.0e-4;             ///< V_t, trapped. Unit: [m^3]
  double valve_gain = 0.0;               ///< K_v. Unit: [m^3/s/(counts sqrt(Pa))]
  double leakage = 0.0;                  ///< C_l. Unit: [m^3/s/Pa]
  double inertia = 0.0;                  ///< J. Unit: [kg m^2]
  double viscous = 0.0;                  ///< b. Unit: [Nm s/rad]
  double coulomb_nm = 0.0;               ///< tau_c. Unit: [Nm]
  double stiction_nm = 0.0;              ///< tau_s >= tau_c. Unit: [Nm]
  double stick_velocity = 1e-4;          ///< Karnopp band. Unit: [rad/s]
  double torque_capacity_nm() const { return supply_pressure_pa * displacement_m3_rad; }
};

struct HydraulicJointState {
  double theta = 0.0;  ///< Unit: [rad]
  double omega = 0.0;  ///< Unit: [rad/s]
  double p_load = 0.0; ///< Unit: [Pa]
  bool stuck = true;
};

class HydraulicJoint {
 public:
  /// locate_events: each stick (the velocity through zero with the drive within stiction) and
  /// breakaway (the drive through the stiction) at its time inside the substep, by linear
  /// interpolation, instead of at the substep's end: the response then moves continuously with
  /// the parameters, which a fit's differences need (the events quantized to substeps make it a
  /// staircase); the rig simulations keep the substep's end (1e-4 s).
  explicit HydraulicJoint(const HydraulicJointParams& p, double substep_s = 1e-4, bool locate_events = false);
  /// Holds command u for dt (integrated in substeps, RK4 while slipping).
  void step(double u_counts, double dt, double tau_ext = 0.0) noexcept;
  const HydraulicJointState& state() const noexcept { return x_; }
  HydraulicJointState& state() noexcept { return x_; }
  /// Torque the joint passes on to the links beyond it (actuator torque less friction). Unit: [Nm]
  double transmitted_torque() const noexcept { return transmitted_; }
  std::function<double(double)> gravity;  ///< tau_g(theta); none when empty. Unit: [Nm]
  const HydraulicJointParams& params() const noexcept { return p_; }

 private:
  void step_located(double u, double dt, double tau_ext) noexcept;
  HydraulicJointParams p_;
  double h_;
  bool locate_ = false;
  HydraulicJointState x_;
  double transmitted_ = 0.0;
};

}  // namespace loopsmith::model
