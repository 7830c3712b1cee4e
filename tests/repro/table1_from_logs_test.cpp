// Table 1 of [HDTS] back from the bundled sweep logs (data/titan2/logs, made by
// make-logs.sh with `sweep sim` from the Table 1 plants): what recipes/table1.sh prints,
// checked against the paper's coefficients. The fitted plant set also reads back as a plant set.
#include <catch2/catch.hpp>
#include <cmath>
#include <fmt/format.h>

#include "loopsmith/ident/fit.hpp"
#include "loopsmith/ident/frf.hpp"
#include "loopsmith/report/ident_report.hpp"
#include "loopsmith/io/log_csv.hpp"
#include "loopsmith/io/plant_set.hpp"
#include "test_util.hpp"

using namespace loopsmith;

TEST_CASE("Table 1 from the bundled stepped-sine logs", "[repro][ident]") {
  const auto paper = io::read_plant_set(test::data_path("titan2/elbow_plants.toml"));
  std::vector<model::FittedPlant> fits;
  for (int i = 1; i <= 4; ++i) {
    const auto path = test::data_path(fmt::format("titan2/logs/posture{}_stepped.csv", i));
    const auto s = io::load_signals(io::read_log_csv(path), {});
    ident::FitOptions o;
    o.sample_rate_hz = 1.0 / s.sample_time_s;
    CHECK(o.sample_rate_hz == 120.0);
    model::FittedPlant p;
    p.name = fmt::format("plant {}", i);
    p.source = path;
    p.sample_rate_hz = o.sample_rate_hz;
    p.frf = ident::analyze_stepped_sine(s);
    p.fit = ident::fit_time_domain(s, ident::fit_frequency_response(p.frf, o), o);
    REQUIRE(p.fit.converged);
    // The paper's K / (a s^3 + b s^2 + s), by hand.
    const auto& den = paper.plants[static_cast<std::size_t>(i - 1)].tf.den();
    const double K = paper.plants[static_cast<std::size_t>(i - 1)].tf.num()[0];
    const double a = den[3], b = den[2];
    INFO(p.name << ": K " << p.fit.velocity_gain << " wn " << p.fit.wn_rad_s << " zeta " << p.fit.zeta);
    CHECK(test::close(p.fit.velocity_gain, K, 0.005));
    CHECK(test::close(p.fit.wn_rad_s, 1.0 / std::sqrt(a), 0.01));
    CHECK(test::close(p.fit.zeta, b / (2.0 * std::sqrt(a)), 0.05));
    CHECK(std::abs(p.fit.bias_counts - 12.0) < 0.1);  // make-logs.sh: --bias 12
    fits.push_back(p);
  }
  const auto back = io::parse_plant_set(io::format_fitted_plant_set(fits), "fitted.toml");
  REQUIRE(back.plants.size() == 4);
  for (std::size_t i = 0; i < 4; ++i) {
    CHECK(back.plants[i].name == fits[i].name);
    const auto n0 = back.plants[i].tf.num().descending(), n1 = fits[i].fit.tf.num().descending();
    const auto d0 = back.plants[i].tf.den().descending(), d1 = fits[i].fit.tf.den().descending();
    REQUIRE(d0.size() == d1.size());
    for (std::size_t k = 0; k < d0.size(); ++k) CHECK(d0[k] == Approx(d1[k]).epsilon(1e-11));
    CHECK(n0[0] == Approx(n1[0]).epsilon(1e-11));
  }
}
