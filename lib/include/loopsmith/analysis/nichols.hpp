// The robustness check of a compensator on a whole plant set ([HDTS] section 4, Fig. 9):
// for every plant P the loop L = Gc P (or P alone), its exact margins (lti/margins.hpp),
// continuous or as it runs at a sample rate, and on request its Nichols curve (gain in dB
// against phase in degrees, the phase continuous in w).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "loopsmith/model/discrete_compensator.hpp"
#include "loopsmith/model/plant.hpp"
#include "loopsmith/lti/margins.hpp"
#include "loopsmith/lti/transfer_function.hpp"
#include "loopsmith/lti/zpk.hpp"

namespace loopsmith::analysis {

struct NicholsOptions {
  /// Sample rate of the loop; 0 analyzes the continuous loop. Unit: [Hz]
  double sample_rate_hz = 0.0;
  /// Compute each loop's Nichols curve (CSV, SVG); off, only margins are computed.
  bool curves = false;
  double w_min_rad_s = 0.01;  ///< curve grid start. Unit: [rad/s]
  double w_max_rad_s = 1000;  ///< curve grid end (clipped below Nyquist when sampled). Unit: [rad/s]
  int points = 500;           ///< curve grid points, log spaced
  /// What the reports call the compensator (its `name`, else its file's stem).
  std::string compensator_name;
  /// The sections the loop runs (a gain file's [joint.discrete]): checked as they are, at their
  /// own rate, which sample_rate_hz must equal. Without them, the compensator by Tustin.
  std::optional<model::DiscreteCompensator> discrete;
  /// Delay the loop adds to every plant's delay_s (model::loop_plant): a compensator's delay_s,
  /// a gain file's compute_delay_samples periods. Unit: [s]
  double loop_delay_s = 0.0;
};

struct NicholsPoint {
  double w_rad_s = 0.0;    ///< Unit: [rad/s]
  double gain_db = 0.0;    ///< 20 log10 |L|. Unit: [dB]
  double phase_deg = 0.0;  ///< arg L, continuous along w. Unit: [deg]
};

/// A loop on the Nichols plane: gain in dB and phase in degrees, continuous in w (an
/// integrator is -90 deg at every w, not +270), from its factored form (lti::AxisLoop).
class LoopShape {
 public:
  LoopShape() : axis_(lti::Zpk{}) {}
  explicit LoopShape(const lti::Zpk& loop) : zpk_(loop), axis_(loop) {}
  NicholsPoint at(double w_rad_s) const;

 private:
  lti::Zpk zpk_;
  lti::AxisLoop axis_;
};

struct LoopResult {
  std::string name;     ///< the plant's name
  lti::Margins margins;
  LoopShape shape;                   ///< evaluates the loop anywhere
  std::vector<NicholsPoint> curve;   ///< only with NicholsOptions::curves
};

struct NicholsResult {
  double sample_rate_hz = 0.0;  ///< 0 for the continuous loop. Unit: [Hz]
  bool has_compensator = false;
  std::string compensator_name;  ///< NicholsOptions::compensator_name, with a compensator
  std::vector<LoopResult> loops;
};

/// A plant's loop as the checks judge it: continuous, or at the sample rate with the gain file's
/// sections or the compensator by Tustin, the plant under the hold with its and the loop's delay.
/// The constructor validates the options (UsageError naming the field).
class LoopMaker {
 public:
  LoopMaker(const lti::TransferFunction* compensator, const NicholsOptions& options);
  lti::Zpk operator()(const model::Plant& plant) const;

 private:
  double T_ = 0.0, delay_s_ = 0.0;
  std::optional<lti::Zpk> comp_;
};

/// compensator may be null (the plants alone).
NicholsResult analyze_nichols(const std::vector<model::Plant>& plants, const lti::TransferFunction* compensator,
                              const NicholsOptions& options);

struct Requirements {
  std::optional<double> gm_db;   ///< each loop's gain margin at least this. Unit: [dB]
  std::optional<double> pm_deg;  ///< each loop's phase margin at least this. Unit: [deg]
  std::optional<double> ms_db;   ///< each loop's peak sensitivity at most this. Unit: [dB]
};

/// One line per loop that falls short ("plant 2: gain margin 18.1 dB < required 20 dB"); an
/// unstable closed loop fails every requirement. Empty: all pass.
std::vector<std::string> check_requirements(const NicholsResult& result, const Requirements& req);

}  // namespace loopsmith::analysis
