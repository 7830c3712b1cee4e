#include "loopsmith/ident/rig_sim.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>

#include "loopsmith/error.hpp"
#include "loopsmith/lti/discretize.hpp"
#include "loopsmith/model/plant.hpp"
#include "loopsmith/model/nonlinearity.hpp"
#include "loopsmith/runtime/hardware.hpp"

namespace loopsmith::ident {

using model::Excitation;
using model::RigLog;

namespace {

// The plant under the zero-order hold, its output through the friction element when there is
// one: the plant moves in kFrictionSubsteps a period, and the element follows the actuator's
// path between them, turning points located by a parabola.
class PlantJoint final : public model::RigJoint {
 public:
  PlantJoint(const lti::TransferFunction& plant, double T, const RigOptions& o)
      : friction_(o.coulomb_deflection_rad > 0.0),
        sub_(friction_ ? kFrictionSubsteps : 1),
        d_(lti::zoh_state_space(plant, T / sub_, o.input_delay_s)),
        element_(friction_ ? model::make_stick_slip(o.coulomb_deflection_rad, o.stiction_ratio) : nullptr),
        x_(Eigen::VectorXd::Zero(d_.Phi.rows())),
        next_(d_.Phi.rows()) {}
  double position() const override { return friction_ ? joint_.y : d_.C.dot(x_); }
  void hold(double v) override {
    for (int j = 0; j < sub_; ++j) {
      next_.noalias() = d_.Phi * x_;
      next_ += d_.Gamma * v;
      x_.swap(next_);
      if (!friction_) continue;
      // The element moves monotonically between turning points: at one (the path reversed at the
      // last substep), first to the parabola's extremum through the three substeps around it.
      // (Stepping to the extremum now, after the element went to x1, is right either side of
      // x1: the moves x0 -> x1 -> peak and x0 -> peak are the same monotone move.)
      const double x2 = d_.C.dot(x_), x1 = x_last_;
      if ((x1 - x_prev_) * (x2 - x1) < 0.0) {
        const double den = x_prev_ - 2.0 * x1 + x2;  // the parabola through (-1, x0), (0, x1), (1, x2)
        const double peak = den != 0.0 ? x1 - 0.125 * (x2 - x_prev_) * (x2 - x_prev_) / den : x1;
        if ((peak - x1) * (x1 - x_prev_) > 0.0) joint_ = element_->step(joint_, peak);
      }
      joint_ = element_->step(joint_, x2);
      x_prev_ = x1;
      x_last_ = x2;
    }
  }

 private:
  bool friction_;
  int sub_;
  lti::DiscreteStateSpace d_;
  std::unique_ptr<model::Nonlinearity> element_;
  model::ElementState joint_{0.0, 0.0, 0};  // at rest, centred in its play
  Eigen::VectorXd x_, next_;
  double x_prev_ = 0.0, x_last_ = 0.0;  // the actuator at the last two substeps (its turning points)
};

}  // namespace

RigLog simulate_rig(const lti::TransferFunction& plant, const std::vector<double>& e, const RigOptions& o) {
  o.validate();
  if (!plant.is_strictly_proper()) throw UsageError("the rig's plant must be strictly proper");
  const bool friction = o.coulomb_deflection_rad > 0.0;
  if (!(o.coulomb_deflection_rad >= 0.0 && std::isfinite(o.coulomb_deflection_rad)))
    throw UsageError(fmt::format("`RigOptions::coulomb_deflection_rad` {} must be a finite angle >= 0 (0: no friction)",
                                 o.coulomb_deflection_rad));
  if (!(o.stiction_ratio >= 1.0 && std::isfinite(o.stiction_ratio)))
    throw UsageError(fmt::format("`RigOptions::stiction_ratio` {} must be at least 1 (1: backlash)", o.stiction_ratio));
  if (friction && o.input_delay_s > 0.0)
    throw UsageError("`RigOptions::coulomb_deflection_rad` with an input delay: the friction's path is not simulated "
                     "through the delay's states");
  const double T = 1.0 / o.sample_rate_hz;
  model::require_delay(o.input_delay_s, "RigOptions::input_delay_s");
  model::delay_samples(o.input_delay_s, T, "the rig's plant");
  PlantJoint joint(plant, T, o);
  return model::run_rig(joint, e, o);
}

}  // namespace loopsmith::ident
