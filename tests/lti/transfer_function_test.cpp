#include "loopsmith/lti/transfer_function.hpp"

#include <catch2/catch.hpp>

#include "test_util.hpp"

using namespace loopsmith::lti;
using C = std::complex<double>;

TEST_CASE("transfer function: the paper's compensator form evaluates as its formula") {
  const double z[] = {0.2};
  const double p[] = {0.06, 15.0};
  const auto gc = TransferFunction::from_compensator_form(10000.0, z, p, 100.0);
  for (double w : {0.001, 0.06, 0.2, 1.0, 15.0, 300.0}) {
    const C s(0.0, w);
    const C expected = 10000.0 * (s / 0.2 + 1.0) / ((s / 0.06 + 1.0) * (s / 15.0 + 1.0)) + 100.0 / s;
    const C got = gc(s);
    CHECK(std::abs(got - expected) <= 1e-12 * std::abs(expected));
  }
  CHECK(gc.type() == 1);
  CHECK(gc.static_gain() == Approx(100.0));  // lim s Gc = ki
  CHECK(gc.is_strictly_proper());
  const auto no_ki = TransferFunction::from_compensator_form(10000.0, z, p, 0.0);
  CHECK(no_ki.dc_gain() == Approx(10000.0));
}

TEST_CASE("transfer function: velocity gain of a Table 1 plant") {
  const TransferFunction p(Polynomial{0.0005311}, Polynomial{0.0007501, 0.01935, 1.0, 0.0});
  CHECK(p.type() == 1);
  CHECK(p.static_gain() == Approx(0.0005311));
  CHECK(std::isinf(p.dc_gain()));
}

TEST_CASE("transfer function: series, parallel and feedback agree pointwise") {
  const TransferFunction a(Polynomial{2.0, 1.0}, Polynomial{1.0, 3.0, 2.0});
  const TransferFunction b(Polynomial{1.0}, Polynomial{1.0, 0.5, 0.0});
  for (double w : {0.01, 0.3, 1.0, 7.0, 100.0}) {
    const C s(0.0, w);
    CHECK(std::abs(series(a, b)(s) - a(s) * b(s)) <= 1e-12 * std::abs(a(s) * b(s)));
    CHECK(std::abs(parallel(a, b)(s) - (a(s) + b(s))) <= 1e-12 * std::abs(a(s) + b(s)));
    const C t = a(s) / (1.0 + a(s));
    CHECK(std::abs(feedback(a)(s) - t) <= 1e-12 * std::abs(t));
    const C t2 = a(s) / (1.0 + a(s) * b(s));
    CHECK(std::abs(feedback(a, b)(s) - t2) <= 1e-12 * std::abs(t2));
  }
}

TEST_CASE("transfer function: poles and zeros") {
  const TransferFunction g(Polynomial{1.0, 3.0}, Polynomial{1.0, 3.0, 2.0});
  const auto p = g.poles();
  REQUIRE(p.size() == 2);
  CHECK(p[0].real() == Approx(-2.0));
  CHECK(p[1].real() == Approx(-1.0));
  const auto z = g.zeros();
  REQUIRE(z.size() == 1);
  CHECK(z[0].real() == Approx(-3.0));
}

TEST_CASE("log grid spans its ends") {
  const auto w = log_grid(0.01, 100.0, 5);
  REQUIRE(w.size() == 5);
  CHECK(w.front() == Approx(0.01));
  CHECK(w[2] == Approx(1.0));
  CHECK(w.back() == 100.0);
}
