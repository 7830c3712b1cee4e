#include "loopsmith/model/gains.hpp"

namespace loopsmith::model {

const GainFileJoint* GainFile::find(const std::string& name) const {
  for (const auto& j : joints)
    if (j.name == name) return &j;
  return nullptr;
}

runtime::ServoCompConfig servo_config(const GainFileJoint& j) {
  return to_servo_config(j.discrete, j.output_limit_counts, j.integral_limit_counts, j.integral_sign_change_factor);
}

}  // namespace loopsmith::model
