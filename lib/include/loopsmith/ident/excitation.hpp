// Excitation a rig plays for identification ([HDTS] section 3: "a sinusoidal command ...
// slowly swept through the frequency range of interest").
//
// - Stepped sine: log-spaced frequencies w_i; each step is `settle` then `dwell`, both whole
//   cycles, at least the given times; the phase runs on continuously across steps and the
//   amplitude moves from the last step's to this one's along a raised cosine over the first
//   `ramp_cycles` of the step (inside the settle part). The settle part never exceeds 40 % of a
//   step, which is what `sweep analyze` discards by default.
//   Amplitude: fixed in counts, or scheduled u_i = y_target / |P(j w_i)| for a target position
//   amplitude on a model P, clipped to [min_amplitude, limit].
// - Logarithmic chirp: u = A sin(phi(t)), phi(t) = w1 L (exp(t/L) - 1), L = T / ln(w2/w1),
//   so that the instantaneous frequency w1 exp(t/L) runs from w1 to w2 in T; raised-cosine
//   tapers at both ends.
// Every sample is within +-limit counts.
#pragma once

#include <vector>

#include "loopsmith/lti/transfer_function.hpp"
#include "loopsmith/model/signals.hpp"

namespace loopsmith::ident {

/// The most samples a plan may have (20 million: 46 h at 120 Hz, 5.6 h at 1 kHz; its CSV stays
/// under the 1 GiB a log may be). A longer plan is a UsageError before any of it is made.
inline constexpr long kMaxExcitationSamples = 20'000'000;

struct SteppedSineOptions {
  double sample_rate_hz = 120.0;       ///< rig sample rate. Unit: [Hz]
  double w_min_rad_s = 2.0;            ///< first step. Unit: [rad/s]
  double w_max_rad_s = 150.0;          ///< last step. Unit: [rad/s]
  int steps = 30;                      ///< number of frequencies, log spaced
  double settle_cycles = 2.0;          ///< settle part, at least this many cycles
  double settle_min_s = 0.6;           ///< ... and at least this long. Unit: [s]
  double dwell_cycles = 4.0;           ///< measured part, at least this many cycles
  double dwell_min_s = 1.5;            ///< ... and at least this long. Unit: [s]
  double ramp_cycles = 1.0;            ///< amplitude ramp between steps. Unit: [cycles]
  double amplitude_counts = 200.0;     ///< fixed amplitude. Unit: [counts]
  double target_amplitude_rad = 0.0;   ///< > 0: schedule for this position amplitude. Unit: [rad]
  double min_amplitude_counts = 10.0;  ///< floor of the scheduled amplitude. Unit: [counts]
  double limit_counts = 1000.0;        ///< |u| never exceeds this. Unit: [counts]
};

struct ChirpOptions {
  double sample_rate_hz = 120.0;    ///< Unit: [Hz]
  double w_min_rad_s = 2.0;         ///< start frequency. Unit: [rad/s]
  double w_max_rad_s = 150.0;       ///< end frequency. Unit: [rad/s]
  double duration_s = 120.0;        ///< Unit: [s]
  double taper_s = 1.0;             ///< raised-cosine taper at each end. Unit: [s]
  double amplitude_counts = 200.0;  ///< Unit: [counts]
  double limit_counts = 1000.0;     ///< Unit: [counts]
};

/// Throws UsageError on options that break a rule (range, counts, rates).
model::Excitation stepped_sine(const SteppedSineOptions& o, const lti::TransferFunction* schedule_plant = nullptr);
model::Excitation log_chirp(const ChirpOptions& o);
/// The stepped sine once at each amplitude of `levels` (o's amplitude replaced), one after the
/// other in that order: the repeated sweeps at several command levels that tell a nonlinearity's
/// kind (ident/frf.hpp, level_diagnosis). Not with a schedule (o.target_amplitude_rad).
model::Excitation stepped_sine_levels(const SteppedSineOptions& o, const std::vector<double>& levels);

/// The log-spaced step frequencies of o. Unit: [rad/s]
std::vector<double> step_frequencies(const SteppedSineOptions& o);

}  // namespace loopsmith::ident
