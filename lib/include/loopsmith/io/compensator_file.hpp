// Compensator TOML (loopsmith-files(5)): a [compensator] table, either the paper's form
//   gain, zeros_rad_s, poles_rad_s, ki  meaning  Gc(s) = gain prod(s/z + 1)/prod(s/p + 1) + ki/s
// ([HDTS] Eq. 1: gain = 10000.0, zeros_rad_s = [0.2], poles_rad_s = [0.06, 15.0], ki = 100.0)
// or `num` / `den` in descending powers of s. Exactly one of the two forms.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "loopsmith/model/compensator.hpp"
#include "loopsmith/model/discrete_compensator.hpp"

namespace loopsmith::io {

model::Compensator parse_compensator(std::string_view text, const std::string& source);
model::Compensator read_compensator(const std::string& path);

/// The compensator of a loop to check, from a compensator file or from one joint of a gain file
/// (a file with `format` or [[joint]] is read as a gain file, in full, and nothing else). From a
/// gain file it carries the sections that loop runs, at the joint's rate: those are checked, not
/// a new discretization of the continuous design.
struct LoopCompensator {
  model::Compensator continuous;                       ///< the design (a gain file's [joint.compensator])
  std::optional<model::DiscreteCompensator> discrete;  ///< a gain file's [joint.discrete]
  /// A gain file's anti-windup and command limit (model::servo_rules).
  std::optional<model::ServoRules> servo;
  double sample_rate_hz = 0.0;                         ///< a gain file's joint rate; 0 otherwise. Unit: [Hz]
  std::string joint;                                   ///< a gain file's joint name
  int compute_delay_samples = 0;                       ///< a gain file's [joint.runtime] compute_delay_samples
  int resolver_bits = 0;                               ///< a gain file's resolver (0: the joint read in rad)
  double counts_per_unit = 1.0;                        ///< a gain file's [joint.runtime] counts_per_unit
  std::vector<std::string> joints;                     ///< every joint of the gain file
  /// What reports call it: the joint's name, else the compensator's `name`, else the file's stem.
  std::string name;
  /// The delay the loop adds to every plant's own at a sample rate (0: continuous): the
  /// compensator's delay_s and, sampled, compute_delay_samples periods. Unit: [s]
  double loop_delay_s(double sample_rate_hz) const;
};
/// joint: the gain file's joint to take; empty takes the only one. InputError (naming the file)
/// when a gain file has no such joint or holds several and none is named.
LoopCompensator read_loop_compensator(const std::string& path, const std::string& joint);

}  // namespace loopsmith::io
