// Frequency-response CSV (loopsmith-files(5)): what `sweep analyze` writes and `fit-plant`
// reads. `# sample_rate_hz = F` and `# method = M` comments, then
// w_rad_s,mag_db,phase_deg,coherence,re,im,log_stddev (phase unwrapped along frequency;
// log_stddev, the scatter of ln H, after the contract's six columns).
#pragma once

#include <string>

#include "loopsmith/model/log_table.hpp"
#include "loopsmith/model/signals.hpp"

namespace loopsmith::io {

std::string format_frf_csv(const model::FrequencyResponse& f);

/// Whether a table is a frequency response (w_rad_s, re and im columns and no command column)
/// rather than a log.
bool is_frf_table(const model::LogTable& table, const std::string& input_column = "u");

/// Reads what format_frf_csv writes (re, im and coherence; sample rate from the comment).
model::FrequencyResponse parse_frf_csv(const model::LogTable& table, const std::string& text);

/// InputError at the row of the first point at or above f's Nyquist frequency (when sampled).
void check_below_nyquist(const model::FrequencyResponse& f, const model::LogTable& table);

/// An analyser's frequency response (a CSV of its own columns) named by the user: each column
/// with its unit stated, never guessed (a Hz column read as rad/s is a factor of 6.28 in every
/// pole). Empty `frequency`: not given.
struct FrfColumns {
  std::string frequency, frequency_unit;  ///< unit "Hz" or "rad/s"
  std::string magnitude, magnitude_unit;  ///< unit "dB" or "linear"
  std::string phase, phase_unit;          ///< unit "deg" or "rad"
  std::string coherence;                  ///< optional, in [0, 1]
  bool given() const { return !frequency.empty() || !magnitude.empty() || !phase.empty() || !coherence.empty(); }
  /// UsageError naming the field when a column or its unit is missing or a unit unknown.
  void validate() const;
};

/// The named columns of table as a frequency response (no sample rate: the caller gives it).
model::FrequencyResponse parse_named_frf(const model::LogTable& table, const FrfColumns& columns);

}  // namespace loopsmith::io
