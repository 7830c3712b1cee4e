#include "loopsmith/io/log_csv.hpp"

#include <cmath>
#include <fast_float/fast_float.h>
#include <fmt/format.h>

#include "loopsmith/error.hpp"
#include "loopsmith/io/atomic_file.hpp"

namespace loopsmith::io {

const std::vector<double>* LogTable::find(const std::string& name) const {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return &columns[i];
  return nullptr;
}

const std::vector<double>& LogTable::get(const std::string& name, const std::string& flag) const {
  if (const auto* c = find(name)) return *c;
  std::string found;
  for (const auto& n : names) found += (found.empty() ? "" : ", ") + n;
  throw InputError(source, 1,
                   fmt::format("no column `{}`{}; the columns are: {}", name,
                               flag.empty() ? "" : fmt::format(" (choose another with {})", flag), found));
}

LogTable parse_log_csv(std::string_view text, const std::string& source) {
  LogTable t;
  t.source = source;
  std::size_t pos = 0;
  int line = 0;
  bool header = false;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view l = text.substr(pos, end - pos);
    pos = end + 1;
    ++line;
    if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
    if (l.empty() || l.front() == '#') continue;
    if (!header) {
      std::size_t a = 0;
      while (a <= l.size()) {
        std::size_t b = l.find(',', a);
        if (b == std::string_view::npos) b = l.size();
        std::string name(l.substr(a, b - a));
        while (!name.empty() && name.front() == ' ') name.erase(0, 1);
        while (!name.empty() && name.back() == ' ') name.pop_back();
        if (name.empty()) throw InputError(source, line, fmt::format("column {} of the header has no name", t.names.size() + 1));
        t.names.push_back(name);
        a = b + 1;
      }
      t.columns.resize(t.names.size());
      header = true;
      continue;
    }
    const char* p = l.data();
    const char* e = l.data() + l.size();
    for (std::size_t c = 0; c < t.names.size(); ++c) {
      while (p < e && *p == ' ') ++p;
      double v = 0.0;
      const auto r = fast_float::from_chars(p, e, v);
      const int column = static_cast<int>(p - l.data()) + 1;
      if (r.ec != std::errc() || (r.ptr < e && *r.ptr != ',' && *r.ptr != ' '))
        throw InputError(source, line,
                         fmt::format("column {} (`{}`), character {}: not a number", c + 1, t.names[c], column));
      if (!std::isfinite(v))
        throw InputError(source, line, fmt::format("column {} (`{}`): {} is not finite", c + 1, t.names[c], v));
      t.columns[c].push_back(v);
      p = r.ptr;
      while (p < e && *p == ' ') ++p;
      if (c + 1 < t.names.size()) {
        if (p >= e || *p != ',')
          throw InputError(source, line, fmt::format("{} fields, the header has {}", c + 1, t.names.size()));
        ++p;
      }
    }
    if (p < e) throw InputError(source, line, fmt::format("more fields than the header's {}", t.names.size()));
    t.lines.push_back(line);
  }
  if (!header) throw InputError(source, 0, "empty log: no header row");
  if (t.lines.empty()) throw InputError(source, 0, "the log has a header but no rows");
  return t;
}

LogTable read_log_csv(const std::string& path) { return parse_log_csv(read_file(path), path); }

}  // namespace loopsmith::io
