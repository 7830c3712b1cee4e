#include "loopsmith/sim/arm_sim.hpp"

#include <cmath>
#include <fmt/format.h>
#include <numbers>

#include "loopsmith/error.hpp"

namespace loopsmith::sim {

ArmSimIo::ArmSimIo(std::vector<ArmSimJoint> joints, TitanArm* titan, std::size_t titan_first, double T)
    : joints_(std::move(joints)), titan_(titan), titan_first_(titan_first), T_(T) {
  if (joints_.size() > runtime::kMaxJoints)
    throw UsageError(fmt::format("the simulated arm has {} joints; a loop runs at most {}", joints_.size(), runtime::kMaxJoints));
  for (std::size_t i = 0; i < joints_.size(); ++i) {
    const bool in_titan = titan_ && i >= titan_first_ && i < titan_first_ + 3;
    if (!in_titan && !joints_[i].servo) throw UsageError(fmt::format("joint {} of the simulated arm has no simulation", i + 1));
    if (in_titan && joints_[i].resolver_bits != 0)
      throw UsageError(fmt::format("joint {} is a base-sensor joint of the simulated Titan II, whose resolver reads "
                                   "angles: resolver_bits must be 0",
                                   i + 1));
  }
  if (titan_ && titan_first_ + 3 > joints_.size()) throw UsageError("the simulated Titan II's three joints are not all in the arm");
  sum_sq_.assign(joints_.size(), 0.0);
  max_.assign(joints_.size(), 0.0);
}

double ArmSimIo::true_position(std::size_t i) const noexcept {
  if (titan_ && i >= titan_first_ && i < titan_first_ + 3) return titan_->q()(static_cast<Eigen::Index>(i - titan_first_));
  return joints_[i].servo->joint_position();
}

void ArmSimIo::read(runtime::ArmReading& in) noexcept {
  std::array<double, 3> q{};
  if (titan_) {
    q = titan_->resolver();
    in.base = titan_->base_sensor();
  }
  for (std::size_t i = 0; i < joints_.size(); ++i) {
    if (titan_ && i >= titan_first_ && i < titan_first_ + 3) {
      in.position[i] = q[i - titan_first_];
      continue;
    }
    const double y = joints_[i].servo->measure();
    const int b = joints_[i].resolver_bits;
    if (b == 0) {
      in.position[i] = y;
    } else {
      // The raw count of a 2^b resolver: the angle in counts, wrapped into one turn.
      const double n = std::ldexp(1.0, b);
      const double c = std::round(y / (2.0 * std::numbers::pi / n));
      in.position[i] = c - n * std::floor(c / n);
    }
  }
}

void ArmSimIo::write(const std::array<double, runtime::kMaxJoints>& u) noexcept {
  if (titan_) titan_->step({u[titan_first_], u[titan_first_ + 1], u[titan_first_ + 2]});
  for (std::size_t i = 0; i < joints_.size(); ++i)
    if (!(titan_ && i >= titan_first_ && i < titan_first_ + 3)) joints_[i].servo->apply(u[i]);
  // The error at the end of the period, against the reference of that period.
  const double t = static_cast<double>(k_) * T_;
  for (std::size_t i = 0; i < joints_.size(); ++i) {
    if (!joints_[i].reference) continue;
    const double e = joints_[i].reference->at(t) - true_position(i);
    sum_sq_[i] += e * e;
    max_[i] = std::max(max_[i], std::abs(e));
  }
  ++k_;
}

TrueTracking ArmSimIo::true_tracking(std::size_t i) const noexcept {
  return {k_ ? std::sqrt(sum_sq_[i] / static_cast<double>(k_)) : 0.0, max_[i]};
}

}  // namespace loopsmith::sim
