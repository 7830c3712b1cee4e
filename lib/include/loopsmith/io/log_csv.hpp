// Log CSV (loopsmith-files(5)): one header row of column names, then rows of numbers; lines
// starting with '#' are comments. Columns are picked by name. Numbers are read with fast_float;
// a field that is empty or not a number is an InputError naming file:line:column.
#pragma once

#include <string>
#include <string_view>

#include "loopsmith/runtime/hardware.hpp"
#include "loopsmith/model/log_table.hpp"
#include "loopsmith/model/signals.hpp"

namespace loopsmith::io {

model::LogTable parse_log_csv(std::string_view text, const std::string& source);
model::LogTable read_log_csv(const std::string& path);

/// Checks that column `time` increases uniformly (each step within 5 % of the median step);
/// returns the sample time. InputError (file:line) otherwise.
double check_uniform_time(const model::LogTable& log, const std::string& time);

/// Picks the columns and checks the log: InputError (file:line) on time that does not increase
/// or is not uniform, fewer than 64 rows, or an excitation column that is constant.
/// |u| >= dac_limit_counts is clipped (reported in clipped_fraction).
model::Signals load_signals(const model::LogTable& log, const model::LogColumns& columns,
                            double dac_limit_counts = runtime::kDacMaxCounts);

}  // namespace loopsmith::io
