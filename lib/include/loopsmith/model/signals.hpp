// The signals of a test on a joint, checked and picked out of a log (io::load_signals), and
// the frequency response measured from them (ident/frf.hpp): what `sweep analyze` hands
// `fit-plant` through an FRF CSV.
#pragma once

#include <complex>
#include <string>
#include <vector>

namespace loopsmith::model {

/// Column names of a log (the defaults of loopsmith-files(5)).
struct LogColumns {
  std::string time = "t";
  std::string input = "u";
  std::string output = "y";
  std::string reference = "r";             ///< used when present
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

struct FrequencyResponse {
  std::vector<double> w_rad_s;          ///< Unit: [rad/s]
  std::vector<std::complex<double>> h;  ///< y over u. Unit: [rad/counts]
  std::vector<double> coherence;        ///< in [0, 1]
  /// Standard deviation of ln H at each point (of both its real part, ln|H|, and its imaginary
  /// part, the phase in rad): what a fit weights by. Empty: unknown (weights from coherence).
  std::vector<double> log_stddev;
  /// Stepped sine only (else empty): at each step, relative to the output's fundamental (RMS to
  /// RMS), the output's part that is not periodic at the step's frequency (noise: what a fit of
  /// the fundamental, its harmonics, a bias and a drift leaves), the output's power at the
  /// harmonics 2.. 5 below Nyquist (distortion), and the level noise alone would give those
  /// harmonics (the distortion's floor). Distortion well above its floor says the response at
  /// that frequency is not linear (friction, a clipped command). Unit: [dB]
  std::vector<double> noise_db, distortion_db, distortion_floor_db;
  /// A stepped sine repeated at several command levels (sweep plan --levels): each point's sweep
  /// level, the median command amplitude of its sweep's steps (closed loop too, where the command
  /// varies along the sweep); empty for one sweep. Unit: [counts]
  std::vector<double> level;
  /// Stepped sine from a log only (else empty; a frequency-response file does not carry it):
  /// each step's command amplitude, the fundamental's (what the friction fit's describing-
  /// function start reads: the actuator's amplitude is |P| times it). Unit: [counts]
  std::vector<double> command_amplitude;
  /// The output's quantum where the log is quantized (a resolver's count: every change of y a
  /// whole number of it), else 0. Unit: [rad]
  double output_quantum = 0.0;
  double sample_rate_hz = 0.0;  ///< rate of the data (0: continuous). Unit: [Hz]
  std::string method;           ///< "stepped-sine", "welch-h1", "welch-indirect"
  std::string source;
};

/// An excitation a rig plays (ident/excitation.hpp plans it).
struct Excitation {
  std::vector<double> t;        ///< sample times from 0. Unit: [s]
  std::vector<double> u;        ///< command. Unit: [counts] (or [rad] for a reference)
  std::vector<double> w_rad_s;  ///< step frequency of each sample; empty for a chirp
  std::vector<double> step_amplitude;  ///< amplitude of each step (stepped sine only)
};

/// A test as the rig logs it (ident/rig_sim.hpp rehearses one).
struct RigLog {
  std::vector<double> t;  ///< Unit: [s]
  std::vector<double> u;  ///< command as sent to the DAC. Unit: [counts]
  std::vector<double> y;  ///< measured position. Unit: [rad]
  std::vector<double> r;  ///< reference (closed loop only). Unit: [rad]
};

}  // namespace loopsmith::model
