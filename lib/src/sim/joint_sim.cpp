#include "loopsmith/sim/joint_sim.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "loopsmith/error.hpp"
#include "loopsmith/lti/state_space.hpp"
#include "loopsmith/lti/zpk.hpp"
#include "loopsmith/model/plant.hpp"

namespace loopsmith::sim {

namespace {
// The plant's input delay, refused over model::kMaxDelaySamples samples (each is a state).
double checked_delay(const JointSimOptions& o) {
  if (o.dac_bits < runtime::kDacBitsMin || o.dac_bits > runtime::kDacBitsMax)
    throw UsageError(fmt::format("`JointSimOptions::dac_bits` {} must be {} to {}", o.dac_bits, runtime::kDacBitsMin,
                                 runtime::kDacBitsMax));
  if (!(o.counts_per_unit > 0.0 && std::isfinite(o.counts_per_unit)))
    throw UsageError(fmt::format("`JointSimOptions::counts_per_unit` {} must be positive", o.counts_per_unit));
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
  if (opt_.friction && opt_.input_delay_s == 0.0) {
    sub_ = lti::zoh_state_space(plant, opt.sample_time_s / kJointSimSubsteps);
    const auto ss = lti::realize(lti::zpk(plant));  // the realization zoh_state_space integrates
    ca_ = ss.C * ss.A;
    cb_ = ss.C.dot(ss.B);
  }
}

double JointSim::actuator_position() const noexcept { return (ss_.C * x_)(0); }

double JointSim::measure() const noexcept {
  const double y = el_.y;
  if (opt_.resolver_count_rad <= 0.0) return y;
  return std::round(y / opt_.resolver_count_rad) * opt_.resolver_count_rad;
}

void JointSim::apply(double u) noexcept {
  const int b = opt_.dac_bits;
  u = opt_.quantize_command ? runtime::dac_output(u, b) : std::clamp(u, runtime::dac_min_counts(b), runtime::dac_max_counts(b));
  if (opt_.counts_per_unit != 1.0) u /= opt_.counts_per_unit;
  if (sub_.Phi.size() > 0) {
    const double h = opt_.sample_time_s / kJointSimSubsteps;
    for (int j = 0; j < kJointSimSubsteps; ++j) {
      scratch_.noalias() = sub_.Phi * x_;
      scratch_ += sub_.Gamma * u;
      el_ = model::follow_hermite(*friction_, el_, sub_.C.dot(x_), sub_.C.dot(scratch_), h * (ca_.dot(x_) + cb_ * u),
                                  h * (ca_.dot(scratch_) + cb_ * u));
      x_.swap(scratch_);
    }
    return;
  }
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
