// A table of logged signals, by column: what io/log_csv.hpp reads from a log CSV (one header
// row of column names, then rows of numbers) and what every stage that takes a log starts from.
#pragma once

#include <string>
#include <vector>

namespace loopsmith::model {

struct LogTable {
  std::string source;                        ///< the file it was read from
  std::vector<std::string> names;            ///< header, in file order
  std::vector<std::vector<double>> columns;  ///< columns[i] holds column names[i]
  std::vector<int> lines;                    ///< file line of each row
  int header_line = 0;                       ///< file line of the header row
  /// What the file holds that is not a column here, each with why ("`Ts` (a scalar)"): a
  /// MAT-file's variables that cannot be columns. A missing column's message lists them.
  std::vector<std::string> unusable;
  /// The column of that name, or nullptr.
  const std::vector<double>* find(const std::string& name) const;
  /// The column of that name; InputError listing the columns found when it is missing, with
  /// `hint` (how to choose another) in parentheses when not empty.
  const std::vector<double>& get(const std::string& name, const std::string& hint) const;
  std::size_t rows() const { return lines.size(); }
};

}  // namespace loopsmith::model
