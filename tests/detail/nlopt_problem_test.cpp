#include "detail/nlopt_problem.hpp"

#include <catch2/catch.hpp>
#include <cmath>

#include "loopsmith/error.hpp"

using loopsmith::detail::NloptProblem;

TEST_CASE("an exception thrown by the objective leaves minimize(), it is not swallowed into a stop") {
  NloptProblem p(nlopt::LN_SBPLX, 2);
  p.opt().set_lower_bounds({-5.0, -5.0});
  p.opt().set_upper_bounds({5.0, 5.0});
  p.opt().set_maxeval(500);
  int calls = 0;
  p.set_objective([&](const double* x) {
    if (++calls == 20) throw loopsmith::InputError("plants.toml", 7, "a bad plant found by the objective");
    return (x[0] - 1.0) * (x[0] - 1.0) + (x[1] + 2.0) * (x[1] + 2.0);
  });
  std::vector<double> x{0.0, 0.0};
  double f = 0.0;
  REQUIRE_THROWS_MATCHES(p.minimize(x, f), loopsmith::InputError,
                         Catch::Matchers::Message("plants.toml:7: a bad plant found by the objective"));
  CHECK(calls == 20);  // stopped at once
}

TEST_CASE("without an error, the minimum, a constraint's exception leaves too") {
  NloptProblem p(nlopt::LN_COBYLA, 2);
  p.opt().set_lower_bounds({-5.0, -5.0});
  p.opt().set_upper_bounds({5.0, 5.0});
  p.opt().set_xtol_rel(1e-10);
  p.opt().set_maxeval(2000);
  p.set_objective([](const double* x) { return (x[0] - 1.0) * (x[0] - 1.0) + (x[1] + 2.0) * (x[1] + 2.0); });
  bool fail = false;
  p.add_constraints(
      [&](const double* x, double* c) {
        if (fail) throw std::bad_alloc();
        c[0] = x[0] - 0.5;  // x0 <= 0.5: the minimum moves to (0.5, -2)
      },
      {1e-12});
  std::vector<double> x{0.0, 0.0};
  double f = 0.0;
  CHECK(p.minimize(x, f) > 0);
  CHECK(x[0] == Approx(0.5).margin(1e-6));
  CHECK(x[1] == Approx(-2.0).margin(1e-6));
  fail = true;
  x = {0.0, 0.0};
  CHECK_THROWS_AS(p.minimize(x, f), std::bad_alloc);
}
