#include "loopsmith/io/units.hpp"

#include <catch2/catch.hpp>
#include <numbers>

#include "loopsmith/error.hpp"

using namespace loopsmith;

TEST_CASE("units: angles need their unit") {
  CHECK(io::parse_angle("5deg", "--theta-max") == Approx(5.0 * std::numbers::pi / 180.0));
  CHECK(io::parse_angle("0.087rad", "--theta-max") == 0.087);
  CHECK(io::parse_angle("87mrad", "--theta-max") == Approx(0.087));
  CHECK(io::parse_angle(" 5 deg ", "--theta-max") == Approx(0.0872664626));
  CHECK_THROWS_WITH(io::parse_angle("5", "--theta-max"), Catch::Contains("give the unit (deg, rad or mrad)"));
  CHECK_THROWS_WITH(io::parse_angle("5furlong", "--theta-max"), Catch::Contains("unknown unit `furlong`"));
  CHECK_THROWS_WITH(io::parse_angle("deg", "--theta-max"), Catch::Contains("not a number"));
  CHECK_THROWS_AS(io::parse_angle("5", "x"), UsageError);
}

TEST_CASE("units: durations") {
  CHECK(io::parse_duration("20s", "--duration") == 20.0);
  CHECK(io::parse_duration("500ms", "--duration") == Approx(0.5));
  CHECK(io::parse_duration("2min", "--duration") == 120.0);
  CHECK_THROWS_AS(io::parse_duration("20", "--duration"), UsageError);
}
