// Frequency response from a sweep log (`sweep analyze`).
//
// Stepped sine. The steps are found from the excitation x (u open loop, r closed loop): the
// zero crossings of x, interpolated between samples, give half periods; a run of half periods
// that agree within `tolerance` is one step, at w = pi * halves / (time of those halves). A
// step-frequency column, where the log has one, is used instead. Each step drops its first
// `discard_fraction` (settling) and fits, by linear least squares on the remaining samples,
//     s(t) = c_s sin(w t) + c_c cos(w t) + c_0 + c_1 t
// to u, y and r alike (offset and drift: an integrating plant drifts with the valve bias). The
// frequency is refined first from the phase drift of x between the two halves of the step. The
// phasor of s is c_s + j c_c; H(jw) = Y / U (closed loop Y/U = (Y/R)/(U/R), the same thing at
// one frequency). Coherence here is the explained fraction of the output's variance,
// (|Y|^2/2) / (|Y|^2/2 + residual variance), times the input's. The estimate's own scatter,
// var ln H = var ln Y + var ln U with var ln X = 2 s^2 / (n |X|^2) per component (s^2 the
// residual variance, n samples), is kept as log_stddev.
//
// Broadband (chirp). Welch averages of Hann-windowed, 50 %-overlapped segments give H1 =
// S_xy/S_xu... with x = u (open loop) or the indirect S_ry/S_ru (closed loop: the noise fed back
// through the loop is not correlated with r, while it is with u), and coherence |S_uy|^2 /
// (S_uu S_yy) (|S_ry|^2 / (S_rr S_yy) closed loop). The position y is analyzed as its first
// difference dy[k] = y[k] - y[k-1] and divided back by (1 - e^{-jwT}): exact for sampled data,
// and it takes the drift of an integrating plant out of the spectra. The scatter of ln H from
// n_d averages is sqrt((1 - g) / (2 n_d g)) (Bendat and Piersol's random error of H1).
#pragma once

#include <complex>
#include <string>
#include <optional>
#include <vector>

#include "loopsmith/model/signals.hpp"

namespace loopsmith::ident {

struct SteppedSineAnalysisOptions {
  double discard_fraction = 0.4;  ///< settling part dropped from each step
  double tolerance = 0.05;        ///< relative spread of half periods within a step
  int min_cycles = 3;             ///< shortest step, in cycles
};

struct WelchOptions {
  int segment = 0;        ///< samples a segment (0: auto, a power of two, >= 8 averages, <= 20 s)
  double overlap = 0.5;   ///< fraction
  double min_relative_input_power = 1e-4;  ///< bins whose input PSD is below this x max are left out
};

/// The points of a stepped-sine response whose harmonic distortion is above what noise alone
/// would give it (model::FrequencyResponse::distortion_db against distortion_floor_db) by more
/// than kDistortionExcessDb: where the response is not that of a linear plant. The excess is the
/// 1e-4 tail of one harmonic's power under noise alone (chi-square with 2 degrees: P(power > r E)
/// = e^-r, r = ln 1e4 = 9.21, 9.64 dB); more harmonics only make noise less likely to reach it.
inline constexpr double kDistortionExcessDb = 9.643;
std::vector<std::size_t> distorted_points(const model::FrequencyResponse& f);

/// The points of a response that carry no information: H = 0, coherence 0 or no finite scatter
/// (a step where the joint never moves beyond the resolver: stuck in its friction, or moving
/// less than a count). fit_frequency_response leaves them out.
std::vector<std::size_t> motionless_points(const model::FrequencyResponse& f);

/// The quantum of a quantized signal (a resolver's count in a logged position): the smallest
/// change between samples, taken when nearly every change (99 %) is a whole number of it to
/// 1e-6; else 0.
double output_quantum(const std::vector<double>& y);

/// The paper's reading of a response measured at several levels ([HDTS]: "matching amplitude and
/// lagging phase is typical for a nonlinearity containing area like hysteresis ...; matching
/// phase and not matching amplitude ... no area such as saturation or deadband"): at each
/// frequency measured at both the lowest and the highest level, the change of gain and phase
/// from the lowest to the highest, each significant when beyond kLevelChangeSigmas times its
/// scatter (from the points' log_stddev): a phase change says hysteresis-type (area: friction,
/// backlash), a gain
/// change alone area-less (deadzone, saturation), neither linear within the scatter; where the
/// lower level's output amplitude is under 3 of the log's quanta (a resolver's counts), no
/// verdict: the quantizer dominates there.
enum class LevelVerdict { kLinear, kHysteresis, kAreaLess, kQuantized };
/// 4 standard deviations: two-sided 6.3e-5 a test, so that over 30 frequencies, gain and phase
/// each, a linear joint is called nonlinear somewhere 0.4 % of the time (3 would be 15 %).
inline constexpr double kLevelChangeSigmas = 4.0;
const char* to_string(LevelVerdict v);
struct LevelChange {
  double w_rad_s = 0.0;
  double gain_change_db = 0.0, phase_change_deg = 0.0;    ///< highest level's over the lowest's
  double gain_scatter_db = 0.0, phase_scatter_deg = 0.0;  ///< their standard deviations
  LevelVerdict verdict = LevelVerdict::kLinear;
};
struct LevelDiagnosis {
  double low_level = 0.0, high_level = 0.0;
  std::vector<LevelChange> points;
};
/// Nullopt for a response of one level (or without log_stddev).
std::optional<LevelDiagnosis> level_diagnosis(const model::FrequencyResponse& f);

/// Throws InputError when no step is found.
model::FrequencyResponse analyze_stepped_sine(const model::Signals& s, const SteppedSineAnalysisOptions& o = {});
model::FrequencyResponse analyze_welch(const model::Signals& s, const WelchOptions& o = {});

/// Whether the excitation looks like a stepped sine (most of the log in steps).
bool looks_stepped(const model::Signals& s, const SteppedSineAnalysisOptions& o = {});

/// A log's frequency response by `method`: "stepped", "welch", or "auto" (stepped when
/// looks_stepped). UsageError naming `LogAnalysis::method` for another.
model::FrequencyResponse analyze_log(const model::Signals& s, const std::string& method,
                                     const SteppedSineAnalysisOptions& stepped = {}, const WelchOptions& welch = {});

}  // namespace loopsmith::ident
