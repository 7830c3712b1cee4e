#include "loopsmith/model/log_table.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "loopsmith/error.hpp"

namespace loopsmith::model {

const std::vector<double>* LogTable::find(const std::string& name) const {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return &columns[i];
  return nullptr;
}

const std::vector<double>& LogTable::get(const std::string& name, const std::string& hint) const {
  if (const auto* c = find(name)) return *c;
  std::string found;
  for (const auto& n : names) found += (found.empty() ? "" : ", ") + n;
  throw InputError(source, header_line > 0 ? header_line : 1,
                   fmt::format("no column `{}`{}; the columns are: {}{}", name, hint.empty() ? "" : " (" + hint + ")", found,
                               unusable.empty() ? "" : fmt::format("; not columns: {}", fmt::join(unusable, ", "))));
}

}  // namespace loopsmith::model
