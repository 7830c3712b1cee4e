// Gain files (loopsmith-files(5)): what design-comp writes and servo-run runs. A gain file is
// a compensator file that also holds, per joint, the discrete form and the runtime settings,
// and the record of the design (plant set, specs, the margins it achieved), so that it explains
// itself. Several joints in one file, one [[joint]] each:
//
//   format = "loopsmith-gains"
//   version = 1
//   [[joint]]
//   name = "elbow"
//   sample_rate_hz = 120.0
//   [joint.compensator]            # the continuous design, as in a compensator file
//   gain = 10000.0 ...
//   [joint.discrete]               # what the loop runs
//   method = "tustin"  prewarp_rad_s = 0.0
//   sections = [[b0, b1, b2, a1, a2], ...]     # cascade, in powers of 1/z, a0 = 1
//   ki = 100.0  integral_rule = "trapezoidal"
//   [joint.runtime]
//   output_limit_counts = 2047.0  integral_limit_counts = 1000.0  integral_sign_change_factor = 0.0
//   [joint.design]                 # the record
//   ...
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "loopsmith/design/discrete_compensator.hpp"
#include "loopsmith/io/compensator_file.hpp"
#include "loopsmith/runtime/servo_config.hpp"

namespace loopsmith::io {

/// One plant's figures as the design achieved them (sampled loop).
struct DesignRecordPlant {
  std::string name;
  double gain_margin_db = 0.0;     ///< Unit: [dB]
  double phase_margin_deg = 0.0;   ///< Unit: [deg]
  double ms_db = 0.0;              ///< Unit: [dB]
  double w_gain_crossover_rad_s = 0.0;  ///< Unit: [rad/s]
  double drive_peak_counts = 0.0;  ///< Unit: [counts]
  bool closed_loop_stable = false;
};

struct DesignRecord {
  std::string plant_set;            ///< the file the design was checked on
  double stiffness_counts_per_rad = 0.0;
  double gm_min_db = 0.0;
  double pm_min_deg = 0.0;
  double theta_max_rad = 0.0;
  double drive_limit_counts = 0.0;
  std::string objective;            ///< "crossover", "ms", or "given" (--from)
  double discretization_max_gain_db = 0.0;   ///< up to a fifth of Nyquist. Unit: [dB]
  double discretization_max_phase_deg = 0.0; ///< up to a fifth of Nyquist. Unit: [deg]
  std::vector<DesignRecordPlant> plants;
};

struct GainFileJoint {
  std::string name;
  double sample_rate_hz = 120.0;     ///< Unit: [Hz]
  Compensator compensator;           ///< the continuous design (paper form)
  design::DiscreteCompensator discrete;
  double output_limit_counts = 2047.0;         ///< Unit: [counts]
  double integral_limit_counts = 1000.0;       ///< Unit: [counts]
  double integral_sign_change_factor = 0.0;    ///< the integral is multiplied by this when the error changes sign
  DesignRecord design;
  int line = 0;
};

struct GainFile {
  std::vector<GainFileJoint> joints;
  const GainFileJoint* find(const std::string& name) const;
};

std::string format_gain_file(const GainFile& g);
/// Validates: sections finite with poles inside the unit circle, positive sample rate and limits.
GainFile parse_gain_file(std::string_view text, const std::string& source);
GainFile read_gain_file(const std::string& path);

/// The runtime's plain struct for one joint.
runtime::ServoCompConfig servo_config(const GainFileJoint& j);

}  // namespace loopsmith::io
