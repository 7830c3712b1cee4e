// Table numbers never print as -0 (report/shown.hpp), checked against the plain double format.
#include "report/shown.hpp"

#include <catch2/catch.hpp>
#include <cmath>


using loopsmith::report::detail::cell;
using loopsmith::report::detail::Shown;

TEST_CASE("shown: a value that rounds to zero prints as 0, at the spec's width") {
  // The plain double format is what printed -0 before.
  CHECK(fmt::format("{:>9.3f}", -0.0004) == "   -0.000");
  CHECK(fmt::format("{:>9.3f}", Shown{-0.0004}) == "    0.000");
  CHECK(fmt::format("{:.2f}%", Shown{-0.001}) == "0.00%");
  CHECK(fmt::format("{}", Shown{-0.0}) == "0");
  CHECK(fmt::format("{:g}", Shown{-0.0}) == "0");
  CHECK(fmt::format("{:<8.1f}|", Shown{-0.04}) == "0.0     |");
  CHECK(fmt::format("{:.0e}", Shown{-0.0}) == "0e+00");
  // Everything else is the double's own text.
  for (const double v : {-0.06, -1.0, -123.456, 0.0004, 5.0})
    for (const char* spec : {"{:>9.3f}", "{:.5g}", "{:.2f}", "{}"})
      CHECK(fmt::format(fmt::runtime(spec), Shown{v}) == fmt::format(fmt::runtime(spec), v));
  for (const double v : {1e-300, -1e-300, -0.0006})  // tiny, yet not zero in these specs
    for (const char* spec : {"{:.5g}", "{}", "{:.3e}"})
      CHECK(fmt::format(fmt::runtime(spec), Shown{v}) == fmt::format(fmt::runtime(spec), v));
  CHECK(cell(NAN, "{:.3f}") == "-");
  CHECK(cell(-INFINITY, "{:.3f}") == "-inf");
  CHECK(cell(-0.0001, "{:.3f}") == "0.000");
}
