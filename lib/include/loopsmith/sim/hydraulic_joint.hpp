// A hydraulic joint after [HDTS], Fig. 6: a servovalve feeding a rotary-equivalent actuator
// that moves the joint's inertia against gravity, payload and friction that sticks and slips.
//
//   valve       Q_L = K_v u sqrt(P_s - sign(u) P_L)            (the square-root pressure drop)
//   chambers    (V_t / (4 beta)) dP_L/dt = Q_L - D w - C_l P_L   (oil compliance, leakage)
//   joint       J dw/dt = D P_L - tau_f - tau_g(theta) + tau_ext, dtheta/dt = w
//   friction    slipping: tau_f = tau_c sign(w) + b w; sticking (|w| < w_stick) while the net
//               torque is within tau_s: w = 0 (Karnopp)
// u in DAC counts (clipped to the DAC's range, runtime/hardware.hpp), P_L the load pressure, D the displacement [m^3/rad].
//
// Linearized in motion (slipping, P_L near 0, tau_c constant), with K_q = K_v sqrt(P_s) and
// K_ce = K_c + C_l (K_c = 0 at u = 0):
//   theta/u = K_q D / (s [ (V_t J / (4 beta)) s^2 + (J K_ce + b V_t / (4 beta)) s + D^2 + K_ce b ])
// which is the fitted K / (a s^3 + b s^2 + s) with
//   K = K_q D / N,  a = V_t J / (4 beta N),  b_fit = (J K_ce + b V_t / (4 beta)) / N,  N = D^2 + K_ce b.
//
// from_plant() builds a joint from a fitted plant. A plant fixes K, wn and zeta, not where the
// damping comes from; here it comes from a tight valve and the joint's viscous friction, not
// from leakage: K_ce is set so that a stalled joint reaches supply pressure within
// stall_counts of the valve range (P_s = K_q u_stall / K_ce), so that holding gravity and
// breaking stiction cost a small part of the DAC; the viscous b then supplies the rest of the
// damping. The inertia follows from the oil column's stiffness and the plant's natural
// frequency (J = 4 beta N a / V_t): the Table 1 resonance is the oil spring against the arm.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "loopsmith/lti/transfer_function.hpp"
#include "loopsmith/model/rig.hpp"

namespace loopsmith::sim {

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

struct FromPlantOptions {
  double torque_capacity_nm = 1200.0;  ///< D P_s (the Titan II's joint 3). Unit: [Nm]
  double supply_pressure_pa = 20.7e6;  ///< Unit: [Pa]
  double bulk_modulus_pa = 2.0e8;      ///< Unit: [Pa]
  double volume_m3 = 1.0e-4;           ///< Unit: [m^3]
  double stall_counts = 40.0;          ///< command that stalls the joint at supply pressure. Unit: [counts]
  double stiction_fraction = 0.15;     ///< tau_s / capacity
  double coulomb_fraction = 0.10;      ///< tau_c / capacity
  /// > 0: the joint's inertia is given (an arm's, at the reference posture) and the oil's
  /// effective bulk modulus follows from it instead (beta = V J / (4 N a)). Unit: [kg m^2]
  double inertia = 0.0;
};

/// Throws UsageError when the plant is not K / (a s^3 + b s^2 + s) with positive coefficients,
/// or is damped less than the valve's own leakage would damp it.
HydraulicJointParams from_plant(const lti::TransferFunction& plant, const FromPlantOptions& o = {});

/// K / (a s^3 + b s^2 + s) of the linearization in motion (the formula above).
lti::TransferFunction linearization(const HydraulicJointParams& p);

struct HydraulicJointState {
  double theta = 0.0;  ///< Unit: [rad]
  double omega = 0.0;  ///< Unit: [rad/s]
  double p_load = 0.0; ///< Unit: [Pa]
  bool stuck = true;
};

class HydraulicJoint {
 public:
  explicit HydraulicJoint(const HydraulicJointParams& p, double substep_s = 1e-4);
  /// Holds command u for dt (integrated in substeps, RK4 while slipping).
  void step(double u_counts, double dt, double tau_ext = 0.0) noexcept;
  const HydraulicJointState& state() const noexcept { return x_; }
  HydraulicJointState& state() noexcept { return x_; }
  /// Torque the joint passes on to the links beyond it (actuator torque less friction). Unit: [Nm]
  double transmitted_torque() const noexcept { return transmitted_; }
  std::function<double(double)> gravity;  ///< tau_g(theta); none when empty. Unit: [Nm]
  const HydraulicJointParams& params() const noexcept { return p_; }

 private:
  HydraulicJointParams p_;
  double h_;
  HydraulicJointState x_;
  double transmitted_ = 0.0;
};

/// "hydraulic joint built from the plant: linearization in motion K / (a s^3 + b s^2 + s); friction
/// ... Nm Coulomb, ... Nm stiction of ... Nm capacity" (a rig log's comment).
std::string describe(const HydraulicJointParams& p);

/// A test of the joint as the rig records it (model/rig.hpp's instruments around it: `sweep sim
/// --rig hydraulic`), from rest at theta = 0 with no load pressure and no gravity.
model::RigLog simulate_hydraulic_rig(const HydraulicJointParams& p, const std::vector<double>& excitation,
                                     const model::RigInstruments& o);

}  // namespace loopsmith::sim
