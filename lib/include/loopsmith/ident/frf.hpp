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
#include <vector>

#include "loopsmith/io/log_csv.hpp"

namespace loopsmith::ident {

/// Column names of a log (DESIGN.md defaults).
struct LogColumns {
  std::string time = "t";
  std::string input = "u";
  std::string output = "y";
  std::string reference = "r";  ///< used when present
  std::string step_frequency = "w_rad_s";  ///< stepped-sine step frequency, used when present
};

/// A checked log: uniform time, enough rows, some excitation.
struct Signals {
  std::string source;
  std::vector<double> t, u, y, r;  ///< r empty: open loop. Units: [s], [counts], [rad], [rad]
  std::vector<double> w_step;      ///< step frequency column, or empty. Unit: [rad/s]
  double sample_time_s = 0.0;      ///< Unit: [s]
  double clipped_fraction = 0.0;   ///< fraction of samples with u at the DAC limit
  bool closed_loop() const { return !r.empty(); }
};

/// Picks the columns and checks the log: InputError (file:line) on time that does not increase
/// or is not uniform (5 % of the median step), fewer than 64 rows, or an excitation column that
/// is constant. dac_limit: |u| >= dac_limit counts is clipped (reported in clipped_fraction).
/// Checks that column `time` increases uniformly (the rules above); returns the sample time.
double check_uniform_time(const io::LogTable& log, const std::string& time);

Signals load_signals(const io::LogTable& log, const LogColumns& columns, double dac_limit_counts = 2047.0);

struct FrequencyResponse {
  std::vector<double> w_rad_s;              ///< Unit: [rad/s]
  std::vector<std::complex<double>> h;      ///< y over u. Unit: [rad/counts]
  std::vector<double> coherence;            ///< in [0, 1]
  /// Standard deviation of ln H at each point (of both its real part, ln|H|, and its imaginary
  /// part, the phase in rad): what a fit weights by. Empty: unknown (weights from coherence).
  std::vector<double> log_stddev;
  double sample_rate_hz = 0.0;              ///< rate of the data (0: continuous)
  std::string method;                       ///< "stepped-sine", "welch-h1", "welch-indirect"
  std::string source;
};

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

/// Throws InputError when no step is found.
FrequencyResponse analyze_stepped_sine(const Signals& s, const SteppedSineAnalysisOptions& o = {});
FrequencyResponse analyze_welch(const Signals& s, const WelchOptions& o = {});

/// Whether the excitation looks like a stepped sine (most of the log in steps).
bool looks_stepped(const Signals& s, const SteppedSineAnalysisOptions& o = {});

/// FRF CSV: `# sample_rate_hz = F` and `# method = M` comments, then
/// w_rad_s,mag_db,phase_deg,coherence,re,im,log_stddev (phase unwrapped along frequency;
/// log_stddev, the scatter of ln H, after the contract's six columns).
std::string format_frf_csv(const FrequencyResponse& f);
/// Whether a table is a frequency response (w_rad_s, re and im columns and no command column)
/// rather than a log.
bool is_frf_table(const io::LogTable& table, const std::string& input_column = "u");

/// Reads what format_frf_csv writes (re, im and coherence; sample rate from the comment).
FrequencyResponse parse_frf_csv(const io::LogTable& table, const std::string& text);

}  // namespace loopsmith::ident
