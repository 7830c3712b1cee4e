// Logs from MATLAB MAT-files (v5, v7 and v7.3, through libmatio), as the log tables every tool
// that reads a log starts from (loopsmith-files(5), "Log MAT-file"). Columns:
//   - a real numeric vector variable (N x 1 or 1 x N, any numeric class): column NAME;
//   - a real numeric matrix N x M: columns NAME:1 .. NAME:M (MATLAB's column index);
//   - a scalar struct's fields, the same way, as NAME.FIELD (nested: NAME.FIELD.SUB), so that a
//     timeseries-like struct gives NAME.Time and NAME.Data (or NAME.Data:k).
// The table's rows are the length shared by most of those columns (the longest on a tie); a
// variable of another length, a scalar, text, a cell, a complex or sparse array is not a column,
// and the table lists it with the reason (a missing column's message names it). Row numbers in
// messages are sample indices (1-based), where a CSV's are file lines.
#pragma once

#include <string>

#include "loopsmith/model/log_table.hpp"

namespace loopsmith::io {

/// The file begins as a MAT-file does (the 116-byte text header of v5/v7, or v7.3's header in
/// its HDF5 user block).
bool is_mat_file(const std::string& path);

/// InputError naming the file (and the variable) when it cannot be read.
model::LogTable read_log_mat(const std::string& path);

/// A log from a MAT-file or a log CSV, by the file's content.
model::LogTable read_log(const std::string& path);

}  // namespace loopsmith::io
