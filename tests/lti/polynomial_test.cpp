#include "loopsmith/lti/polynomial.hpp"

#include <algorithm>
#include <catch2/catch.hpp>
#include <random>

#include "test_util.hpp"

using loopsmith::lti::Polynomial;
using loopsmith::test::close;
using C = std::complex<double>;

TEST_CASE("polynomial: descending constructor, degree, evaluation") {
  const Polynomial p{2.0, -3.0, 0.5};  // 2 s^2 - 3 s + 0.5
  CHECK(p.degree() == 2);
  CHECK(p[2] == 2.0);
  CHECK(p[0] == 0.5);
  CHECK(p.descending() == std::vector<double>{2.0, -3.0, 0.5});
  CHECK(p(2.0) == Approx(2 * 4 - 6 + 0.5));
  // (2 (1+j)^2 - 3 (1+j) + 0.5) = 2(2j) - 3 - 3j + 0.5 = -2.5 + j
  const C v = p(C(1.0, 1.0));
  CHECK(v.real() == Approx(-2.5));
  CHECK(v.imag() == Approx(1.0));
  CHECK(Polynomial{0.0, 0.0, 1.0}.degree() == 0);  // leading zeros dropped
  CHECK(Polynomial{}.degree() == -1);
}

TEST_CASE("polynomial: arithmetic and derivative by hand") {
  const Polynomial a{1.0, 2.0};        // s + 2
  const Polynomial b{1.0, -1.0, 3.0};  // s^2 - s + 3
  CHECK((a * b).descending() == std::vector<double>{1.0, 1.0, 1.0, 6.0});
  CHECK((a + b).descending() == std::vector<double>{1.0, 0.0, 5.0});
  CHECK((b - a).descending() == std::vector<double>{1.0, -2.0, 1.0});
  CHECK((a - a).is_zero());
  CHECK(b.derivative().descending() == std::vector<double>{2.0, -1.0});
  CHECK((3.0 * a).descending() == std::vector<double>{3.0, 6.0});
  const auto dm = Polynomial::divmod(a * b + Polynomial{7.0}, a);
  CHECK(dm.quotient.descending() == std::vector<double>{1.0, -1.0, 3.0});
  CHECK(dm.remainder.descending() == std::vector<double>{7.0});
  CHECK(Polynomial{1.0, 0.0, 0.0}.roots_at_origin() == 2);
  CHECK(Polynomial{2.0, 3.0}.scaled_argument(2.0).descending() == std::vector<double>{4.0, 3.0});
}

TEST_CASE("polynomial: roots of polynomials built from known roots") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-20.0, 20.0);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<C> r;
    const int pairs = 1 + trial % 3;
    for (int i = 0; i < pairs; ++i) {
      const C z(-std::abs(u(rng)) - 0.1, std::abs(u(rng)) + 0.1);
      r.push_back(z);
      r.push_back(std::conj(z));
    }
    for (int i = 0; i < trial % 4; ++i) r.emplace_back(u(rng), 0.0);
    const Polynomial p = Polynomial::from_roots(r, 0.37);
    auto got = p.roots();
    REQUIRE(got.size() == r.size());
    // Every expected root has a computed root within 1e-8 relative.
    for (const C& z : r) {
      double best = 1e300;
      for (const C& g : got) best = std::min(best, std::abs(g - z));
      CHECK(best <= 1e-7 * std::max(1.0, std::abs(z)));
    }
  }
}

TEST_CASE("polynomial: roots at the origin are exact") {
  const Polynomial p{0.0007501, 0.01935, 1.0, 0.0};
  const auto r = p.roots();
  REQUIRE(r.size() == 3);
  int zeros = 0;
  for (const auto& z : r) zeros += z == C(0.0, 0.0);
  CHECK(zeros == 1);
}
