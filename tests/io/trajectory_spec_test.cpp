// The reference a servo-run follows, from --trajectory: every quantity with its unit, read by
// the one unit parser; a CSV read by its header's names.
#include "loopsmith/io/trajectory_spec.hpp"

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "loopsmith/error.hpp"

using namespace loopsmith;
using Kind = runtime::Trajectory::Kind;

namespace {
constexpr double kPi = std::numbers::pi;

std::string write_temp(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / ("loopsmith_traj_" + name);
  std::ofstream(path) << text;
  return path.string();
}
}  // namespace

TEST_CASE("trajectory: frequencies in Hz, kHz or rad/s, read exactly") {
  // The issue: `sine:5deg,2rad/s`, `2foo` and `2kHz` all ran at 2 Hz.
  const auto a = io::parse_trajectory("sine:5deg,2rad/s", "--trajectory");
  CHECK(a.kind == Kind::kSine);
  CHECK(a.amplitude_rad == 5.0 * kPi / 180.0);
  CHECK(a.frequency_hz == Approx(1.0 / kPi).epsilon(1e-15));
  CHECK(io::parse_trajectory("sine:5deg,2kHz", "--trajectory").frequency_hz == 2000.0);
  CHECK(io::parse_trajectory("triangle:1mrad,0.1Hz", "--trajectory").frequency_hz == 0.1);
  CHECK_THROWS_WITH(io::parse_trajectory("sine:5deg,2foo", "--trajectory"), Catch::Contains("`foo` is not a unit of a frequency"));
  CHECK_THROWS_WITH(io::parse_trajectory("sine:5deg,2", "--trajectory"), Catch::Contains("a bare number is refused"));
  CHECK_THROWS_WITH(io::parse_trajectory("sine:5deg,0Hz", "--trajectory"), Catch::Contains("must be positive"));
  CHECK_THROWS_WITH(io::parse_trajectory("sine:5,1Hz", "--trajectory"), Catch::Contains("a bare number is refused"));
}

TEST_CASE("trajectory: a ramp is a rate") {
  // The issue: `ramp:5deg/s` was refused.
  CHECK(io::parse_trajectory("ramp:5deg/s", "--trajectory").rate_rad_s == 5.0 * kPi / 180.0);
  CHECK(io::parse_trajectory("ramp:0.1rad/s", "--trajectory").rate_rad_s == 0.1);
  CHECK_THROWS_WITH(io::parse_trajectory("ramp:1deg", "--trajectory"),
                    Catch::Contains("`deg` is not a unit of an angular rate"));
}

TEST_CASE("trajectory: a CSV is read by its header, never by position") {
  // r before t: the columns are taken by name (the issue: `r,t` was read as `t,r`).
  const auto swapped = io::parse_trajectory("csv:" + write_temp("swapped.csv", "r,t\n0,0\n0.25,1\n0.5,2\n"), "x");
  REQUIRE(swapped.t.size() == 3);
  CHECK(swapped.t[1] == 1.0);
  CHECK(swapped.r[1] == 0.25);
  // A headerless file is refused, not read with its first row as names.
  CHECK_THROWS_WITH(io::parse_trajectory("csv:" + write_temp("bare.csv", "0,0\n1,0.1\n"), "x"),
                    Catch::Contains("bare.csv:1: the first row is numbers: a header row of column names is needed"));
  // A unit in a cell is not a number (files hold rad; the issue: `1,5deg` ran as 5 rad).
  CHECK_THROWS_WITH(io::parse_trajectory("csv:" + write_temp("units.csv", "t,r\n0,0\n1,5deg\n"), "x"),
                    Catch::Contains("units.csv:3"));
  CHECK_THROWS_AS(io::parse_trajectory("csv:" + write_temp("nor.csv", "t,y\n0,0\n1,1\n"), "x"), InputError);
  CHECK_THROWS_WITH(io::parse_trajectory("csv:" + write_temp("back.csv", "t,r\n0,0\n1,1\n0.5,1\n"), "x"),
                    Catch::Contains("back.csv:4: times must increase"));
}
