#include "loopsmith/io/units.hpp"

#include <catch2/catch.hpp>
#include <numbers>

#include "loopsmith/error.hpp"

using namespace loopsmith;
using io::Quantity;

namespace {
constexpr double kPi = std::numbers::pi;
}

TEST_CASE("units: angles need their unit") {
  CHECK(io::parse_angle("5deg", "--theta-max") == 5.0 * kPi / 180.0);
  CHECK(io::parse_angle("0.087rad", "--theta-max") == 0.087);
  CHECK(io::parse_angle("87mrad", "--theta-max") == Approx(0.087).epsilon(1e-15));
  CHECK(io::parse_angle(" 5 deg ", "--theta-max") == 5.0 * kPi / 180.0);
  CHECK(io::parse_angle("-1e-3rad", "x") == -1e-3);
  CHECK_THROWS_WITH(io::parse_angle("deg", "--theta-max"), Catch::Contains("not an angle"));
  CHECK_THROWS_WITH(io::parse_angle("", "--theta-max"), Catch::Contains("not an angle"));
  CHECK_THROWS_WITH(io::parse_angle("5furlong", "--theta-max"), Catch::Contains("`furlong` is not a unit of an angle"));
  CHECK_THROWS_WITH(io::parse_angle("5DEG", "x"), Catch::Contains("`DEG` is not a unit"));
  CHECK_THROWS_WITH(io::parse_angle("5deg/s", "x"), Catch::Contains("`deg/s` is not a unit of an angle"));
  CHECK_THROWS_WITH(io::parse_angle("infdeg", "x"), Catch::Contains("not a finite number"));
  CHECK_THROWS_WITH(io::parse_angle("nan rad", "x"), Catch::Contains("not a finite number"));
  CHECK_THROWS_WITH(io::parse_angle("1e400deg", "x"), Catch::Contains("not a finite number"));
  CHECK_THROWS_AS(io::parse_angle("5", "x"), UsageError);
}

TEST_CASE("units: a bare number is refused with both of its readings, each right") {
  // The case: 0.001 meant as rad was hinted "e.g. 0.001deg", 57 times too small. The
  // refusal now shows 0.001rad = 0.0573deg and 0.001deg = 1.75e-05rad (hand: 0.001*180/pi,
  // 0.001*pi/180).
  CHECK_THROWS_WITH(io::parse_angle("0.001", "--coulomb-deflection"),
                    Catch::Contains("--coulomb-deflection 0.001: a bare number is refused") &&
                        Catch::Contains("write 0.001rad (= 0.0573deg) or 0.001deg (= 1.75e-05rad)"));
  CHECK_THROWS_WITH(io::parse_duration("20", "--duration"), Catch::Contains("write 20s (= 2e+04ms) or 20ms (= 0.02s)"));
  CHECK_THROWS_WITH(io::parse_quantity("2", Quantity::kFrequency, "sine"),
                    Catch::Contains("write 2Hz (= 12.6rad/s) or 2rad/s (= 0.318Hz)"));
  CHECK_THROWS_WITH(io::parse_quantity("5", Quantity::kAngularRate, "ramp"),
                    Catch::Contains("write 5rad/s (= 286deg/s) or 5deg/s (= 0.0873rad/s)"));
}

TEST_CASE("units: durations") {
  CHECK(io::parse_duration("20s", "--duration") == 20.0);
  CHECK(io::parse_duration("500ms", "--duration") == 0.5);
  CHECK(io::parse_duration("2min", "--duration") == 120.0);
  CHECK_THROWS_WITH(io::parse_duration("2h", "--duration"), Catch::Contains("`h` is not a unit of a duration (use s, ms or min)"));
}

TEST_CASE("units: frequencies in Hz or rad/s, each returned in the unit asked for") {
  CHECK(io::parse_quantity("0.1Hz", Quantity::kFrequency, "x") == 0.1);
  CHECK(io::parse_quantity("2kHz", Quantity::kFrequency, "x") == 2000.0);
  CHECK(io::parse_quantity("2rad/s", Quantity::kFrequency, "x") == Approx(1.0 / kPi).epsilon(1e-15));
  CHECK(io::parse_quantity("2rad/s", Quantity::kAngularFrequency, "x") == 2.0);
  CHECK(io::parse_quantity("1Hz", Quantity::kAngularFrequency, "x") == 2.0 * kPi);
  CHECK(io::parse_quantity("1kHz", Quantity::kAngularFrequency, "x") == Approx(2000.0 * kPi).epsilon(1e-15));
  // The issue's `2foo` ran at 2 Hz.
  CHECK_THROWS_WITH(io::parse_quantity("2foo", Quantity::kFrequency, "x"), Catch::Contains("`foo` is not a unit of a frequency"));
  CHECK_THROWS_WITH(io::parse_quantity("2hz", Quantity::kFrequency, "x"), Catch::Contains("`hz` is not a unit"));
}

TEST_CASE("units: angular rates") {
  CHECK(io::parse_quantity("5deg/s", Quantity::kAngularRate, "x") == 5.0 * kPi / 180.0);
  CHECK(io::parse_quantity("0.2rad/s", Quantity::kAngularRate, "x") == 0.2);
  CHECK(io::parse_quantity("3mrad/s", Quantity::kAngularRate, "x") == Approx(3e-3).epsilon(1e-15));
  CHECK_THROWS_WITH(io::parse_quantity("5deg", Quantity::kAngularRate, "ramp"),
                    Catch::Contains("`deg` is not a unit of an angular rate (use rad/s, deg/s or mrad/s)"));
}
