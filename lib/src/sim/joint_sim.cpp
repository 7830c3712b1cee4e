#include "loopsmith/sim/joint_sim.hpp"

#include <algorithm>
#include <cmath>

#include "loopsmith/model/plant.hpp"

namespace loopsmith::sim {

namespace {
// The plant's input delay, refused over model::kMaxDelaySamples samples (each is a state).
double checked_delay(const JointSimOptions& o) {
  model::require_delay(o.input_delay_s, "JointSimOptions::input_delay_s");
  model::delay_samples(o.input_delay_s, o.sample_time_s, "the simulated joint");
  return o.input_delay_s;
}
}  // namespace

JointSim::JointSim(const lti::TransferFunction& plant, const JointSimOptions& opt)
    : opt_(opt), ss_(lti::zoh_state_space(plant, opt.sample_time_s, checked_delay(opt))) {
  x_ = Eigen::VectorXd::Zero(ss_.Phi.rows());
  scratch_ = x_;
  if (opt_.friction) friction_ = model::make_stick_slip(opt_.coulomb_deflection_rad, opt_.stiction_ratio);
  el_ = {0.0, 0.0, 0};
}

double JointSim::actuator_position() const noexcept { return (ss_.C * x_)(0); }

double JointSim::measure() const noexcept {
  const double y = el_.y;
  if (opt_.resolver_count_rad <= 0.0) return y;
  return std::round(y / opt_.resolver_count_rad) * opt_.resolver_count_rad;
}

void JointSim::apply(double u) noexcept {
  u = opt_.quantize_command ? runtime::dac_output(u) : std::clamp(u, runtime::kDacMinCounts, runtime::kDacMaxCounts);
  scratch_.noalias() = ss_.Phi * x_;
  x_ = scratch_ + ss_.Gamma * u;
  const double xa = actuator_position();
  if (friction_) {
    el_ = friction_->step(el_, xa);
  } else {
    el_ = {xa, xa, 0};
  }
}

}  // namespace loopsmith::sim
