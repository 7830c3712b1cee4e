#include "loopsmith/session/arm_backends.hpp"

#include <cmath>
#include <numbers>

#include "loopsmith/error.hpp"

namespace loopsmith::session {

SimulatedArm::SimulatedArm(const ArmSpec& spec, const model::PlantSet* plants, const std::vector<runtime::Trajectory>& refs,
                           const SimulatedArmOptions& o) {
  const double T = spec.sample_time_s;
  by_.resize(spec.joints());
  std::vector<sim::ArmSimJoint> sj(spec.joints());
  if (!spec.servo.empty() && !plants) throw UsageError("a simulated arm with servo joints needs their plant set");
  for (std::size_t i = 0; i < spec.servo.size(); ++i) {
    const model::GainFileJoint& gj = spec.servo[i];
    const auto named = o.plant_for.find(gj.name);
    std::string pick = named != o.plant_for.end() ? named->second : o.plant_name;
    if (pick.empty())
      for (const auto& p : plants->plants)
        if (p.name == gj.name) pick = p.name;
    const model::Plant& plant = model::pick_plant(*plants, pick);
    model::require_strictly_proper(plant, plants->source);
    by_[i] = plant.name;
    sim::JointSimOptions so;
    so.sample_time_s = T;
    so.friction = o.friction;
    so.dac_bits = gj.dac_bits;
    so.counts_per_unit = gj.counts_per_unit;
    if (gj.resolver_bits) so.resolver_count_rad = 2.0 * std::numbers::pi / std::ldexp(1.0, gj.resolver_bits);
    if (o.exact_io) {
      so.quantize_command = false;  // still clipped at the DAC's range
      if (gj.resolver_bits == 0) so.resolver_count_rad = 0.0;
    }
    const bool own = o.plant_friction && plant.friction;  // the joint's fitted friction
    so.coulomb_deflection_rad = own ? plant.friction->coulomb_deflection_rad : o.coulomb_deflection_rad;
    so.stiction_ratio = own ? plant.friction->stiction_ratio : o.stiction_ratio;
    so.input_delay_s = plant.delay_s;
    joints_.push_back(std::make_unique<sim::JointSim>(plant.tf, so));
    sj[i] = {joints_.back().get(), gj.resolver_bits, &refs[i]};
  }
  if (spec.base_sensor) {
    sim::TitanArmOptions arm = o.titan.arm;
    arm.control_period_s = T;
    titan_ = std::make_unique<sim::TitanArm>(arm, o.titan.q0);
    for (std::size_t k = spec.base_sensor_first(); k < spec.joints(); ++k) {
      sj[k] = {nullptr, 0, &refs[k]};
      by_[k] = "Titan II";
    }
  }
  io_ = std::make_unique<sim::ArmSimIo>(std::move(sj), titan_.get(), spec.base_sensor_first(), T);
}

sim::Replay load_arm_replay(const ArmSpec& spec, const model::LogTable& log, const std::string& y_col, const std::string& r_col) {
  if (spec.base_sensor)
    throw UsageError("a replay runs servo joints; base-sensor joints also need the base wrench, which the log does not keep");
  const std::vector<std::string> names = spec.names();
  std::vector<sim::ReplayColumns> cols;
  for (const auto& n : names)
    cols.push_back(names.size() == 1 ? sim::ReplayColumns{y_col, r_col} : sim::ReplayColumns{"y_" + n, "r_" + n});
  sim::Replay replay = sim::load_replay(log, cols, spec.sample_time_s);
  for (std::size_t i = 0; i < spec.servo.size(); ++i)  // the log keeps the angles the loop unwrapped
    if (spec.servo[i].resolver_bits) sim::to_resolver_counts(replay.y[i], spec.servo[i].resolver_bits);
  return replay;
}

}  // namespace loopsmith::session
