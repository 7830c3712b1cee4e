// Numbers in tables and text lines (private to lib/src/report): formatted as a double with the
// cell's spec, but never as "-0": a value that rounds to zero at the spec's precision (-0.0004
// at {:.3f}, an exact -0.0) is printed as 0, with the spec's width. JSON's rule is in json.hpp.
#pragma once

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <string>

namespace loopsmith::report::detail {

/// Wrap a double given to fmt: fmt::format("{:>9.3f}", Shown{v}).
struct Shown {
  double v;
};

/// Whether formatted text (padding around it allowed) is a negative zero: "-0", "-0.000", "-0e+00".
inline bool is_negative_zero_text(const char* b, const char* e) {
  while (b < e && *b == ' ') ++b;
  if (b == e || *b != '-') return false;
  ++b;
  bool digit = false;
  for (; b < e && *b != 'e' && *b != 'E' && *b != ' '; ++b) {
    if (*b == '0') digit = true;
    else if (*b != '.') return false;
  }
  return digit;
}

/// A table cell: "-" (or `none`) for NaN, inf and -inf spelled out, else the value by spec.
inline std::string cell(double v, const char* spec, const char* none = "-") {
  if (std::isnan(v)) return none;
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return fmt::format(fmt::runtime(spec), Shown{v});
}

}  // namespace loopsmith::report::detail

template <>
struct fmt::formatter<loopsmith::report::detail::Shown> : fmt::formatter<double> {
  template <typename FormatContext>
  auto format(const loopsmith::report::detail::Shown& s, FormatContext& ctx) const -> decltype(ctx.out()) {
    fmt::memory_buffer buf;
    fmt::basic_format_context<fmt::appender, char> inner(fmt::appender(buf), {});
    fmt::formatter<double>::format(s.v, inner);
    if (loopsmith::report::detail::is_negative_zero_text(buf.data(), buf.data() + buf.size())) {
      buf.clear();
      fmt::formatter<double>::format(0.0, inner);
    }
    return std::copy(buf.begin(), buf.end(), ctx.out());
  }
};
