// [HDTS], Table 1: the pole locations printed beside the four elbow plants. The listed
// coefficients are rounded to four significant digits, so poles computed from them can agree
// with the printed ones only to about 0.005: each printed number (real part, imaginary part)
// is checked to that. (Plant 4 is off by 0.0036 in both parts, 0.0051 as a complex distance.)
#include <catch2/catch.hpp>

#include "loopsmith/io/plant_set.hpp"
#include "test_util.hpp"

using namespace loopsmith;

TEST_CASE("Table 1: poles from the coefficients agree with the paper's list within 0.005") {
  const auto set = io::read_plant_set(test::data_path("titan2/elbow_plants.toml"));
  REQUIRE(set.plants.size() == 4);
  for (const auto& p : set.plants) {
    INFO(p.name);
    const auto poles = p.tf.poles();
    REQUIRE(poles.size() == p.reference_poles.size());
    for (const auto& ref : p.reference_poles) {
      double best = 1e300;
      for (const auto& z : poles)
        best = std::min(best, std::max(std::abs(z.real() - ref.real()), std::abs(z.imag() - ref.imag())));
      CHECK(best <= 0.005);
    }
  }
}

TEST_CASE("Table 1: every plant is K / (a s^3 + b s^2 + s) with one integrator") {
  const auto set = io::read_plant_set(test::data_path("titan2/elbow_plants.toml"));
  for (const auto& p : set.plants) {
    CHECK(p.tf.type() == 1);
    CHECK(p.tf.den()[1] == 1.0);
    CHECK(p.tf.den().degree() == 3);
  }
}
