// The simulated arm as the executive's I/O backend (`servo-run --io sim`): each servo joint a
// sim::JointSim from its plant, the base-sensor joints (when the arm has them) the simulated
// Titan II (sim/titan_arm.hpp: hydraulic joints, stick-slip, the base sensor and its noise).
// A joint whose gain file says resolver_bits reads as that resolver's raw count, wrapping at each
// turn, as the rig's would; the others read the (quantized) angle.
// The simulation also knows what no rig measures: each joint's true angle, so it keeps the
// tracking error of the true angle against the reference at the end of each period (the error
// tune-basesensor reports), beside the executive's error of the measurement.
#pragma once

#include <cstddef>
#include <vector>

#include "loopsmith/runtime/executive.hpp"
#include "loopsmith/runtime/trajectory.hpp"
#include "loopsmith/sim/joint_sim.hpp"
#include "loopsmith/sim/titan_arm.hpp"

namespace loopsmith::sim {

/// One joint of the simulated arm, in the loop's order.
struct ArmSimJoint {
  JointSim* servo = nullptr;   ///< a servo joint's simulation; null for a base-sensor joint
  int resolver_bits = 0;       ///< 0: read the angle; else raw counts of a 2^bits resolver
  const runtime::Trajectory* reference = nullptr;  ///< for the true tracking error
};

struct TrueTracking {
  double rms_rad = 0.0;  ///< Unit: [rad]
  double max_rad = 0.0;  ///< Unit: [rad]
};

class ArmSimIo final : public runtime::ArmIo {
 public:
  /// joints: every joint in the loop's order; titan: the arm whose joints 1-3 are the loop's
  /// joints titan_first .. titan_first + 2 (null: no base-sensor joints). Throws UsageError when
  /// a servo joint has no simulation, or a base-sensor joint a resolver in counts.
  ArmSimIo(std::vector<ArmSimJoint> joints, TitanArm* titan, std::size_t titan_first, double sample_time_s);
  void read(runtime::ArmReading& reading) noexcept override;
  void write(const std::array<double, runtime::kMaxJoints>& command_counts) noexcept override;

  /// The joint's true angle now. Unit: [rad]
  double true_position(std::size_t joint) const noexcept;
  TrueTracking true_tracking(std::size_t joint) const noexcept;

 private:
  std::vector<ArmSimJoint> joints_;
  TitanArm* titan_;
  std::size_t titan_first_;
  double T_;
  long k_ = 0;
  std::vector<double> sum_sq_, max_;
};

}  // namespace loopsmith::sim
