// The drive constraint of [HDTS], Eq. 2 (section 4, step 5; Fig. 10): the command a joint's
// reference can ask of the valve must stay inside the DAC,
//   |Gc / (1 + Gc P)|(jw) * theta_max <= 1000 counts   for every w and every plant P,
// with theta_max = 5 deg the largest reference step (1000 counts is half the 12-bit range, for
// conservatism). The peak over w is exact: the minimum of |1 + Gc P| / |Gc| found by the
// certified search of lti/axis_search.hpp on the factored loop, not read off a grid, and checked
// against a grid.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "loopsmith/units.hpp"
#include "loopsmith/model/discrete_compensator.hpp"
#include "loopsmith/model/plant.hpp"
#include "loopsmith/lti/zpk.hpp"
#include "loopsmith/lti/transfer_function.hpp"

namespace loopsmith::analysis {

struct DriveOptions {
  double theta_max_rad = 5.0 * kRadPerDeg;  ///< reference amplitude. Unit: [rad]
  double limit_counts = 1000.0;                        ///< allowed command peak. Unit: [counts]
  double sample_rate_hz = 0.0;  ///< 0: continuous; else Tustin compensator, ZOH plant. Unit: [Hz]
  bool curves = false;          ///< also tabulate |Gc/(1+Gc P)| theta_max on a grid (SVG)
  double w_min_rad_s = 0.01;    ///< Unit: [rad/s]
  double w_max_rad_s = 1000.0;  ///< Unit: [rad/s]
  int points = 400;
  bool verify = true;           ///< check the peak against a 400-point grid (off inside searches)
  /// The sections the loop runs (a gain file's [joint.discrete]), checked as they are at their
  /// own rate, which sample_rate_hz must equal; without them, the compensator by Tustin.
  std::optional<model::DiscreteCompensator> discrete;
  /// Delay the loop adds to every plant's delay_s (model::loop_plant): a compensator's delay_s,
  /// a gain file's compute_delay_samples periods. Unit: [s]
  double loop_delay_s = 0.0;
  /// DAC counts per unit of the compensator's output (a gain file's counts_per_unit): the peak
  /// |Gc/(1 + Gc P)| theta_max is in the compensator's unit, times this in counts.
  double counts_per_unit = 1.0;
  /// Throws UsageError naming the field that breaks a rule.
  void validate() const;
};

struct DrivePeak {
  std::string name;
  double peak_counts = 0.0;    ///< max over w of |Gc/(1+Gc P)| theta_max. Unit: [counts]
  double peak_db = 0.0;        ///< 20 log10(peak_counts). Unit: [dB re 1 count]
  double w_peak_rad_s = 0.0;   ///< where the peak is. Unit: [rad/s]
  double margin_db = 0.0;      ///< 20 log10(limit / peak); negative when over. Unit: [dB]
  bool closed_loop_stable = false;
  bool pass = false;           ///< stable and peak <= limit
  bool verified = true;        ///< the peak and the stability agreed with their independent checks
  std::string disagreement;    ///< what did not, when not verified
  std::vector<double> w_rad_s, counts_db;  ///< the curve, with DriveOptions::curves
};

struct DriveResult {
  DriveOptions options;
  std::vector<DrivePeak> plants;
  bool all_pass() const;
};

/// |Gc/(1 + Gc P)| theta_max for one plant (with its delay_s and the options' loop_delay_s),
/// exactly (peak and where).
DrivePeak drive_peak(const lti::TransferFunction& compensator, const model::Plant& plant, const DriveOptions& options);
/// The same for a delay-free plant.
DrivePeak drive_peak(const lti::TransferFunction& compensator, const lti::TransferFunction& plant,
                     const DriveOptions& options);

/// The same for a compensator and a plant in factored form on the same axis (continuous, or the
/// scaled w-plane of a loop as it runs: a discrete compensator's to_w_plane, the sampled plant).
DrivePeak drive_peak(const lti::Zpk& compensator, const lti::Zpk& plant, const DriveOptions& options);

DriveResult analyze_drive(const std::vector<model::Plant>& plants, const lti::TransferFunction& compensator,
                          const DriveOptions& options);

/// One line per plant that fails ("plant 1: drive peak 274.7 counts > limit 272 counts at 1.6 rad/s",
/// "plant 2: closed loop is unstable").
std::vector<std::string> check_drive(const DriveResult& r);

}  // namespace loopsmith::analysis
