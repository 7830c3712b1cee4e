#include "io/toml_util.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fmt/format.h>

#include "loopsmith/error.hpp"

namespace loopsmith::io::detail {

toml::table parse_toml(std::string_view text, const std::string& source) {
  try {
    return toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw InputError(source, static_cast<int>(e.source().begin.line),
                     fmt::format("TOML syntax error: {}", e.description()));
  }
}

int line_of(const toml::node& n) { return static_cast<int>(n.source().begin.line); }

bool has(const toml::table& t, std::string_view key) { return t.get(key) != nullptr; }

namespace {

// Edit distance (insertions, deletions, substitutions; case ignored).
std::size_t distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      const bool same = std::tolower(static_cast<unsigned char>(a[i - 1])) == std::tolower(static_cast<unsigned char>(b[j - 1]));
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (same ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

}  // namespace

void check_keys(const toml::table& t, std::initializer_list<std::string_view> known, const std::string& source,
                const std::string& where) {
  for (const auto& [key, node] : t) {
    const std::string_view k = key.str();
    if (std::find(known.begin(), known.end(), k) != known.end()) continue;
    std::string_view best;
    std::size_t best_d = 3;  // suggest within two edits
    for (const std::string_view c : known)
      if (const std::size_t d = distance(k, c); d < best_d) best_d = d, best = c;
    std::string list;
    for (const std::string_view c : known) list += fmt::format("{}{}", list.empty() ? "" : ", ", c);
    throw InputError(source, line_of(node),
                     fmt::format("{}: unknown key `{}`{} (the keys here are: {}); a key not read is a setting not "
                                 "applied, so it is refused",
                                 where, k, best.empty() ? "" : fmt::format(", did you mean `{}`?", best), list));
  }
}

std::string get_name(const toml::node& n, const std::string& source, const std::string& where) {
  if (!n.is_string()) throw InputError(source, line_of(n), fmt::format("`name` of {} must be a string", where));
  const std::string& s = n.as_string()->get();
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c < 0x20 || c == 0x7f)
      throw InputError(source, line_of(n),
                       fmt::format("`name` of {} has a control character (code {}) at byte {}: names are printed in "
                                   "tables, CSV and SVG",
                                   where, static_cast<int>(c), i + 1));
  }
  return s;
}

std::string type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::string: return "string";
    case toml::node_type::integer: return "integer";
    case toml::node_type::floating_point: return "float";
    case toml::node_type::boolean: return "boolean";
    case toml::node_type::array: return "array";
    case toml::node_type::table: return "table";
    case toml::node_type::date: return "date";
    case toml::node_type::time: return "time";
    case toml::node_type::date_time: return "date-time";
    default: return "value";
  }
}

namespace {
double number_of(const toml::node& n, const std::string& source, const std::string& what) {
  double v = 0.0;
  if (const auto* i = n.as_integer()) {
    v = static_cast<double>(i->get());
  } else if (const auto* f = n.as_floating_point()) {
    v = f->get();
  } else {
    throw InputError(source, line_of(n), fmt::format("{} must be a number, not a {}", what, type_name(n)));
  }
  if (!std::isfinite(v)) throw InputError(source, line_of(n), fmt::format("{} is {}, not a finite number", what, v));
  return v;
}
}  // namespace

double get_number(const toml::table& t, std::string_view key, const std::string& source, int table_line,
                  const std::string& where) {
  const toml::node* n = t.get(key);
  if (!n) throw InputError(source, table_line, fmt::format("{} has no `{}`", where, key));
  return number_of(*n, source, fmt::format("`{}` of {}", key, where));
}

double get_number_or(const toml::table& t, std::string_view key, double fallback, const std::string& source,
                     const std::string& where) {
  const toml::node* n = t.get(key);
  if (!n) return fallback;
  return number_of(*n, source, fmt::format("`{}` of {}", key, where));
}

double get_delay(const toml::table& t, const std::string& source, const std::string& where) {
  const double d = get_number_or(t, "delay_s", 0.0, source, where);
  if (!(d >= 0.0))
    throw InputError(source, line_of(*t.get("delay_s")),
                     fmt::format("`delay_s` of {} is {:g}: a delay is a time >= 0 s (the command arrives that late)", where, d));
  return d;
}

std::vector<double> get_number_array(const toml::table& t, std::string_view key, const std::string& source,
                                     int table_line, const std::string& where, bool allow_empty) {
  const toml::node* n = t.get(key);
  if (!n) throw InputError(source, table_line, fmt::format("{} has no `{}`", where, key));
  const toml::array* a = n->as_array();
  if (!a)
    throw InputError(source, line_of(*n),
                     fmt::format("`{}` of {} must be an array of numbers, not a {}", key, where, type_name(*n)));
  if (a->empty() && !allow_empty)
    throw InputError(source, line_of(*n), fmt::format("`{}` of {} is empty", key, where));
  std::vector<double> v;
  v.reserve(a->size());
  std::size_t i = 0;
  for (const toml::node& e : *a) {
    // The fast path formats no message; only a bad element pays for one.
    if (const auto* f = e.as_floating_point(); f && std::isfinite(f->get())) {
      v.push_back(f->get());
    } else {
      v.push_back(number_of(e, source, fmt::format("element {} of `{}` of {}", i + 1, key, where)));
    }
    ++i;
  }
  return v;
}

}  // namespace loopsmith::io::detail
