#include "loopsmith/model/gains.hpp"

namespace loopsmith::model {

const GainFileJoint* GainFile::find(const std::string& name) const {
  for (const auto& j : joints)
    if (j.name == name) return &j;
  return nullptr;
}

runtime::ServoCompConfig servo_config(const GainFileJoint& j) {
  runtime::ServoCompConfig c =
      to_servo_config(j.discrete, j.output_limit_counts, j.integral_limit_counts, j.integral_sign_change_factor);
  if (j.counts_per_unit != 1.0) {
    // The cascade is linear: scaling its first section scales its output; ki scales the integral.
    c.sections[0].b0 *= j.counts_per_unit;
    c.sections[0].b1 *= j.counts_per_unit;
    c.sections[0].b2 *= j.counts_per_unit;
    c.ki *= j.counts_per_unit;
  }
  return c;
}

ServoRules servo_rules(const GainFileJoint& j) {
  ServoRules r;
  r.integral_sign_change_factor = j.integral_sign_change_factor;
  r.integral_limit = j.integral_limit_counts / j.counts_per_unit;
  r.output_limit = j.output_limit_counts / j.counts_per_unit;
  r.dac_bits = j.dac_bits;
  r.counts_per_unit = j.counts_per_unit;
  return r;
}

runtime::JointLoopConfig loop_config(const GainFileJoint& j) {
  runtime::JointLoopConfig l;
  l.range = {j.position_min_rad, j.position_max_rad};
  l.resolver_bits = j.resolver_bits;
  l.compute_delay_samples = j.compute_delay_samples;
  return l;
}

}  // namespace loopsmith::model
