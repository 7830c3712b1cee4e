// A hydraulic joint built from a plant, and the rig test of one. The joint itself (valve, oil,
// inertia, Karnopp friction) is model/hydraulic_joint.hpp's.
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

#include <string>
#include <vector>

#include "loopsmith/lti/transfer_function.hpp"
#include "loopsmith/model/hydraulic_joint.hpp"
#include "loopsmith/model/rig.hpp"

namespace loopsmith::sim {

using model::HydraulicJoint;
using model::HydraulicJointParams;
using model::HydraulicJointState;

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

/// "hydraulic joint built from the plant: linearization in motion K / (a s^3 + b s^2 + s); friction
/// ... Nm Coulomb, ... Nm stiction of ... Nm capacity" (a rig log's comment).
std::string describe(const HydraulicJointParams& p);

/// A test of the joint as the rig records it (model/rig.hpp's instruments around it: `sweep sim
/// --rig hydraulic`), from rest at theta = 0 with no load pressure and no gravity.
model::RigLog simulate_hydraulic_rig(const HydraulicJointParams& p, const std::vector<double>& excitation,
                                     const model::RigInstruments& o);

}  // namespace loopsmith::sim
