#include "loopsmith/analysis/nichols.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "loopsmith/io/compensator_file.hpp"
#include "loopsmith/report/nichols_report.hpp"
#include "loopsmith/lti/discretize.hpp"
#include "loopsmith/io/plant_set.hpp"
#include "test_util.hpp"

using namespace loopsmith;

namespace {
double wrap180(double a) { return std::remainder(a, 360.0); }
}  // namespace

TEST_CASE("nichols: curves are L(jw), their phase continuous and equal to arg L mod 360") {
  const auto set = io::read_plant_set(test::data_path("titan2/elbow_plants.toml"));
  const auto comp = io::read_compensator(test::data_path("titan2/eq1_compensator.toml"));
  for (double fs : {0.0, 120.0}) {
    analysis::NicholsOptions opt;
    opt.curves = true;
    opt.sample_rate_hz = fs;
    opt.points = 2000;
    const auto r = analysis::analyze_nichols(set.plants, &comp.tf, opt);
    REQUIRE(r.loops.size() == 4);
    for (std::size_t i = 0; i < 4; ++i) {
      const auto& curve = r.loops[i].curve;
      REQUIRE(curve.size() == 2000);
      const auto L = lti::series(comp.tf, set.plants[i].tf);
      // Sampled: the plant's ZOH in partial fractions worked by hand, the compensator at Tustin's
      // s = (2/T)(z - 1)/(z + 1).
      const double T = 1.0 / 120.0;
      const auto& pd = set.plants[i].tf.den();
      auto sampled = [&](double w) {
        const std::complex<double> z = std::polar(1.0, w * T);
        return comp.tf(2.0 / T * (z - 1.0) / (z + 1.0)) *
               test::zoh_third_order_by_hand(set.plants[i].tf.num()[0] / pd[1], pd[3] / pd[1], pd[2] / pd[1], T, z);
      };
      for (std::size_t k = 0; k < curve.size(); ++k) {
        const auto l = fs > 0 ? sampled(curve[k].w_rad_s) : L.at(curve[k].w_rad_s);
        CHECK(curve[k].gain_db == Approx(20 * std::log10(std::abs(l))).margin(1e-9));
        CHECK(wrap180(curve[k].phase_deg - std::arg(l) * 180 / std::numbers::pi) == Approx(0.0).margin(1e-7));
        if (k > 0) CHECK(std::abs(curve[k].phase_deg - curve[k - 1].phase_deg) < 10.0);
      }
      // Type 2 at w -> 0 (the integral path and the plant's integrator): the phase tends to -180,
      // the same branch continuous and sampled.
      CHECK(r.loops[i].shape.at(1e-7).phase_deg == Approx(-180.0).margin(0.01));
      CHECK(curve.front().phase_deg == Approx(-138.6).margin(0.5));  // 0.01 rad/s: 100/s meets the lag
    }
  }
}

TEST_CASE("nichols: requirements name the failing plants") {
  const auto set = io::read_plant_set(test::data_path("titan2/elbow_plants.toml"));
  const auto comp = io::read_compensator(test::data_path("titan2/eq1_compensator.toml"));
  const auto r = analysis::analyze_nichols(set.plants, &comp.tf, {});
  CHECK(analysis::check_requirements(r, {20.0, 60.0, 1.5}).empty());
  const auto fails = analysis::check_requirements(r, {25.0, std::nullopt, std::nullopt});
  REQUIRE(fails.size() == 1);  // plant 2 (24.23 dB) fails; plants 1, 3, 4 (25.5, 28.5, 28.9) pass
  CHECK_THAT(fails[0], Catch::StartsWith("plant 2: gain margin 24.233 dB"));
  // The paper's specs (section 4): at least 20 dB and phase margin near 90 deg, on every plant.
  for (const auto& l : r.loops) {
    CHECK(l.margins.gain_margin_db >= 20.0);
    CHECK(l.margins.phase_margin_deg >= 75.0);
    CHECK(l.margins.closed_loop_stable);
  }
}

TEST_CASE("nichols: JSON writes an infinite margin as null") {
  const auto set = io::parse_plant_set("[[plant]]\nname = \"lag\"\nnum = [0.5]\nden = [1.0, 1.0]\n", "x.toml");
  const auto r = analysis::analyze_nichols(set.plants, nullptr, {});
  const std::string j = report::margins_json(r);
  CHECK_THAT(j, Catch::Contains("\"gain_margin_db\": null"));
  CHECK_THAT(j, Catch::Contains("\"phase_margin_deg\": null"));
  CHECK_THAT(j, Catch::Contains("\"closed_loop_stable\": true"));
}
