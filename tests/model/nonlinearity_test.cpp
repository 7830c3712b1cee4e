#include "loopsmith/model/nonlinearity.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <random>

#include "loopsmith/error.hpp"
#include "loopsmith/io/nonlinearity_spec.hpp"

using namespace loopsmith::model;
using loopsmith::io::parse_nonlinearity;
using C = std::complex<double>;

namespace {
// The crudest independent check: a million-sample march of the element and a rectangle-rule
// Fourier coefficient (accurate to ~1e-5, with no event handling at all).
C brute_force_df(const Nonlinearity& e, double A) {
  const int n = 1 << 20;
  auto s = e.rest(-A);
  C acc = 0.0;
  for (int pass = 0; pass < 2; ++pass)
    for (int k = 1; k <= n; ++k) {
      const double th = -std::numbers::pi / 2 + 2 * std::numbers::pi * k / n;
      s = e.step(s, A * std::sin(th));
      if (pass == 1) acc += s.y * C(std::sin(th), std::cos(th));
    }
  return acc * (2.0 / n) / A;
}
}  // namespace

TEST_CASE("describing functions: numeric quadrature agrees with every closed form to 1e-7") {
  std::vector<std::unique_ptr<Nonlinearity>> els;
  els.push_back(make_relay(2.0));
  els.push_back(make_hysteresis_relay(1.5, 0.3));
  els.push_back(make_deadzone(0.4));
  els.push_back(make_saturation(0.7));
  els.push_back(make_backlash(0.25));
  for (double r : {1.0, 1.1, 1.25, 1.5, 2.0, 3.0, 5.0, 10.0}) els.push_back(make_stick_slip(0.001, r));
  for (const auto& e : els) {
    const double a0 = std::max(e->threshold(), 1e-3);
    for (double f : {1.0001, 1.01, 1.3, 2.0, 5.0, 30.0, 1000.0}) {
      const double A = a0 * f;
      const C an = *e->analytic_df(A);
      const C nu = numeric_describing_function(*e, A);
      INFO(e->name() << " A=" << A << " analytic " << an << " numeric " << nu);
      CHECK(std::abs(an - nu) <= 1e-7 * std::max(1.0, std::abs(an)));
    }
  }
}

TEST_CASE("describing functions: the closed forms agree with a brute-force march") {
  for (double r : {1.0, 2.0, 10.0}) {
    const auto e = make_stick_slip(0.001, r);
    for (double A : {0.0013 * r, 0.004 * r, 0.02}) {
      if (A <= e->threshold()) continue;
      CHECK(std::abs(*e->analytic_df(A) - brute_force_df(*e, A)) < 2e-5);
    }
  }
}

TEST_CASE("describing functions: stick-slip at r = 1 is backlash of total width 2d") {
  const auto ss = make_stick_slip(0.002, 1.0);
  const auto bl = make_backlash(0.002);
  for (double A : {0.00201, 0.003, 0.01, 0.5}) {
    CHECK(std::abs(*ss->analytic_df(A) - *bl->analytic_df(A)) < 1e-15);
    // The textbook backlash form, beta = b/A:
    const double beta = 0.002 / A;
    const C textbook((std::numbers::pi / 2 + std::asin(1 - 2 * beta) + 2 * (1 - 2 * beta) * std::sqrt(beta * (1 - beta))) /
                         std::numbers::pi,
                     -4.0 / std::numbers::pi * beta * (1 - beta));
    CHECK(std::abs(*bl->analytic_df(A) - textbook) < 1e-14);
  }
  // Below the breakaway amplitude the load never moves.
  CHECK(std::abs(*make_stick_slip(0.001, 3.0)->analytic_df(0.0019)) == 0.0);
  CHECK(make_stick_slip(0.001, 3.0)->output_amplitude(0.005) == Approx(0.004));
}

TEST_CASE("describing functions: a user's table element, numeric only") {
  // table:1:1,2:1 is a unit saturation at 1, written as points.
  const auto t = make_piecewise_linear({{1.0, 1.0}, {2.0, 1.0}});
  const auto s = make_saturation(1.0);
  CHECK_FALSE(t->analytic_df(3.0).has_value());
  for (double A : {0.5, 1.5, 3.0, 10.0}) CHECK(std::abs(describing_function(*t, A) - *s->analytic_df(A)) < 1e-9);
}

TEST_CASE("describing functions: element specs") {
  CHECK(parse_nonlinearity("stick-slip:1mrad,2", "--nonlinearity")->threshold() == Approx(0.0015));
  CHECK(parse_nonlinearity("backlash:0.5rad", "--nonlinearity")->name() == "backlash:0.5");
  CHECK_THROWS_WITH(parse_nonlinearity("stick-slip:1mrad", "--nonlinearity"), Catch::Contains("takes 2 parameters"));
  CHECK_THROWS_WITH(parse_nonlinearity("stick-slip:1mrad,0.5", "--nonlinearity"), Catch::Contains("at least 1"));
  CHECK_THROWS_WITH(parse_nonlinearity("backlash:-1rad", "--nonlinearity"), Catch::Contains("must be positive"));
  CHECK_THROWS_WITH(parse_nonlinearity("gearbox:1", "--nonlinearity"), Catch::Contains("unknown element `gearbox`"));
  CHECK_THROWS_AS(parse_nonlinearity("table:2rad:1rad,1rad:1rad", "x"), loopsmith::UsageError);
  // Every element parameter but stick-slip's ratio is an angle with its unit, as on every flag.
  CHECK(parse_nonlinearity("deadzone:2mrad", "x")->name() == parse_nonlinearity("deadzone:0.002rad", "x")->name());
  CHECK_THROWS_WITH(parse_nonlinearity("relay:1", "--nonlinearity"), Catch::Contains("a bare number is refused"));
  CHECK_THROWS_WITH(parse_nonlinearity("table:1:1", "--nonlinearity"), Catch::Contains("a bare number is refused"));
  CHECK_THROWS_WITH(parse_nonlinearity("stick-slip:1mrad,2deg", "x"), Catch::Contains("`2deg` is not a number"));
}

TEST_CASE("hermite_pieces' shortcut agrees with the turning points found by the quadratic", "[model][nonlinearity]") {
  // The shortcut (one piece when the slope has one sign at both ends and its vertex outside the
  // stretch) against hermite_turning_pieces on 200,000 random cubics, many of them monotone.
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  int shortcut = 0;
  for (int i = 0; i < 200000; ++i) {
    const double p0 = n(rng), p1 = p0 + n(rng), v0 = n(rng), v1 = n(rng);
    double a[3], b[3];
    const int na = hermite_pieces(p0, p1, v0, v1, a), nb = hermite_turning_pieces(p0, p1, v0, v1, b);
    REQUIRE(na == nb);
    for (int k = 0; k < na; ++k) REQUIRE(a[k] == b[k]);
    shortcut += na == 1 ? 1 : 0;
  }
  CHECK(shortcut > 20000);
}
