// The backends servo-run builds for an arm (session/servo_session.hpp's ArmSpec): the simulated
// arm (every servo joint a sim::JointSim from its plant and its gain file entry's DAC and resolver,
// the base-sensor joints the simulated Titan II) and the replay of an arm's log.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "loopsmith/model/log_table.hpp"
#include "loopsmith/model/plant.hpp"
#include "loopsmith/runtime/trajectory.hpp"
#include "loopsmith/session/servo_session.hpp"
#include "loopsmith/sim/arm_sim.hpp"
#include "loopsmith/sim/fine_motion_setup.hpp"
#include "loopsmith/sim/replay_io.hpp"

namespace loopsmith::session {

struct SimulatedArmOptions {
  /// A servo joint's plant: plant_for[joint], else plant_name, else the plant named as the joint,
  /// else the set's first (simulated_by() says which).
  std::string plant_name;
  std::map<std::string, std::string> plant_for;
  bool friction = true;
  bool exact_io = false;                   ///< no DAC rounding (still clipped), no resolver quantization unless counts are read
  double coulomb_deflection_rad = 0.001;   ///< Unit: [rad]
  double stiction_ratio = 1.5;
  /// A plant's [plant.friction] (its fitted friction) instead of the two above, where it has one
  /// (servo-run: unless the friction flags are given).
  bool plant_friction = true;
  sim::FineMotionSetup titan;              ///< the base-sensor joints' arm; run at the loop's period
};

class SimulatedArm {
 public:
  /// plants: the servo joints' plant set (may be null without servo joints). The references must
  /// outlive the arm. InputError or UsageError naming the set for a plant it cannot simulate.
  SimulatedArm(const ArmSpec& spec, const model::PlantSet* plants, const std::vector<runtime::Trajectory>& references,
               const SimulatedArmOptions& options);
  sim::ArmSimIo& io() noexcept { return *io_; }
  /// Per joint: the plant's name, or "Titan II".
  const std::vector<std::string>& simulated_by() const noexcept { return by_; }

 private:
  std::vector<std::unique_ptr<sim::JointSim>> joints_;
  std::unique_ptr<sim::TitanArm> titan_;
  std::unique_ptr<sim::ArmSimIo> io_;
  std::vector<std::string> by_;
};

/// An arm's log as its replay: each servo joint's measurement (measurement_column for a single
/// joint, else y_<joint>; a resolver joint's logged angles turned back into the counts it read) and
/// its logged reference (reference_column, else r_<joint>) where the log has it. UsageError for
/// base-sensor joints (the log keeps no base wrench).
sim::Replay load_arm_replay(const ArmSpec& spec, const model::LogTable& log, const std::string& measurement_column,
                            const std::string& reference_column);

}  // namespace loopsmith::session
