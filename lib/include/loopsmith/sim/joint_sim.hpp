// A joint as the servo sees it, simulated from a plant model: the valve command (counts) drives
// the plant P (exactly discretized under the DAC's zero-order hold, integer counts, clipped at
// the 12-bit range), the actuator position x reaches the joint through friction with
// compliance (stick-slip, model/nonlinearity.hpp; off with --no-friction), and the resolver
// reads the joint position in counts of 2 pi / 4096 rad. The element follows the actuator's
// continuous path between samples (kJointSimSubsteps exact ZOH substeps a period, a cubic
// Hermite on each cut at its turning points: model::follow_hermite), as the cycle simulation's
// loop does (analysis/cycle_simulation.hpp), so that a slip stops where the actuator turns; with
// an input delay it moves at the samples (the delayed command switches within the period). The arm's I/O backend over such joints
// is sim/arm_sim.hpp.
#pragma once

#include <memory>

#include "loopsmith/model/nonlinearity.hpp"
#include "loopsmith/lti/discretize.hpp"
#include "loopsmith/lti/transfer_function.hpp"
#include "loopsmith/runtime/hardware.hpp"

namespace loopsmith::sim {

struct JointSimOptions {
  double sample_time_s = 1.0 / 120.0;  ///< Unit: [s]
  bool friction = true;
  double coulomb_deflection_rad = 0.001;  ///< d = F_c / k. Unit: [rad]
  double stiction_ratio = 1.5;            ///< F_s / F_c
  bool quantize_command = true;           ///< whole DAC counts (runtime::dac_output); else only clipped to its range
  int dac_bits = runtime::kDacBitsDefault;  ///< the DAC's range, +-2^(dac_bits-1) counts
  /// DAC counts per unit of the plant's input: the plant sees counts / this (a gain file's
  /// counts_per_unit; 1: the plant's input is counts).
  double counts_per_unit = 1.0;
  double resolver_count_rad = runtime::kResolverCountRad;  ///< 0 disables. Unit: [rad]
  /// The command reaches the plant this late (the plant's delay_s), at most
  /// model::kMaxDelaySamples samples: exact under the hold, fraction and all. Unit: [s]
  double input_delay_s = 0.0;
};

/// Substeps a period of the actuator's path under friction.
inline constexpr int kJointSimSubsteps = 8;

class JointSim {
 public:
  JointSim(const lti::TransferFunction& plant, const JointSimOptions& options);
  /// The resolver reading now. Unit: [rad]
  double measure() const noexcept;
  /// Applies the command for one sample period. Unit: [counts]
  void apply(double command_counts) noexcept;
  double joint_position() const noexcept { return el_.y; }
  double actuator_position() const noexcept;

 private:
  JointSimOptions opt_;
  lti::DiscreteStateSpace ss_;
  lti::DiscreteStateSpace sub_;  ///< with friction and no delay: the plant over a substep
  Eigen::RowVectorXd ca_;        ///< C A of the realization both discretize: the path's slope
  double cb_ = 0.0;
  Eigen::VectorXd x_;
  Eigen::VectorXd scratch_;
  std::unique_ptr<model::Nonlinearity> friction_;
  model::ElementState el_;
};

}  // namespace loopsmith::sim
