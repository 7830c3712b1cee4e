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

}  // namespace loopsmith::io
