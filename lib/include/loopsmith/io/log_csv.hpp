// Log CSV (DESIGN.md): one header row of column names, then rows of numbers; lines starting
// with '#' are comments. Columns are picked by name. Numbers are read with fast_float; a field
// that is empty or not a number is an InputError naming file:line:column.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace loopsmith::io {

struct LogTable {
  std::string source;
  std::vector<std::string> names;            ///< header, in file order
  std::vector<std::vector<double>> columns;  ///< columns[i] holds column names[i]
  std::vector<int> lines;                    ///< file line of each row
  /// The column of that name, or nullptr.
  const std::vector<double>* find(const std::string& name) const;
  /// The column of that name; InputError listing the columns found when it is missing.
  const std::vector<double>& get(const std::string& name, const std::string& flag) const;
  std::size_t rows() const { return lines.size(); }
};

LogTable parse_log_csv(std::string_view text, const std::string& source);
LogTable read_log_csv(const std::string& path);

}  // namespace loopsmith::io
