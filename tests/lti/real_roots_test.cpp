#include "loopsmith/lti/real_roots.hpp"

#include <algorithm>
#include <catch2/catch.hpp>
#include <random>
#include <sstream>

#include "test_util.hpp"

using loopsmith::lti::Polynomial;
using loopsmith::lti::positive_real_roots;
using C = std::complex<double>;

namespace {
// Positive real roots by the general solver: companion eigenvalues with a negligible imaginary
// part. The independent reference.
std::vector<double> by_eigenvalues(const Polynomial& p) {
  std::vector<double> r;
  for (const auto& z : p.roots())
    if (std::abs(z.imag()) <= 1e-7 * std::abs(z) && z.real() > 0.0) r.push_back(z.real());
  std::sort(r.begin(), r.end());
  return r;
}
}  // namespace

TEST_CASE("real roots: simple cases by hand") {
  const auto r12 = positive_real_roots(Polynomial{1.0, -3.0, 2.0});
  REQUIRE(r12.size() == 2);
  CHECK(r12[0] == Approx(1.0).epsilon(1e-15));
  CHECK(r12[1] == Approx(2.0).epsilon(1e-15));
  CHECK(positive_real_roots(Polynomial{1.0, 3.0, 2.0}).empty());  // roots -1, -2
  CHECK(positive_real_roots(Polynomial{1.0, 0.0, 1.0}).empty());  // +-j
  auto r = positive_real_roots(Polynomial{1.0, 0.0, -2.0});
  REQUIRE(r.size() == 1);
  CHECK(r[0] == Approx(std::sqrt(2.0)).epsilon(1e-15));
  // A root at the origin is not positive.
  CHECK(positive_real_roots(Polynomial{1.0, -1.0, 0.0}) == std::vector<double>{1.0});  // exact: linear
  CHECK(positive_real_roots(Polynomial{5.0}).empty());
  CHECK(positive_real_roots(Polynomial{}).empty());
}

TEST_CASE("real roots: a double root (tangency) is found once") {
  const std::vector<C> roots{{2.0, 0.0}, {2.0, 0.0}, {5.0, 0.0}, {-1.0, 0.0}};
  const auto r = positive_real_roots(Polynomial::from_roots(roots));
  REQUIRE(r.size() == 2);
  CHECK(r[0] == Approx(2.0).epsilon(1e-6));
  CHECK(r[1] == Approx(5.0).epsilon(1e-12));
}

TEST_CASE("real roots: find the roots a random polynomial was built from") {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_real_distribution<double> lg(-4.0, 4.0);
  int checked = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    // Roots spread over eight decades, real and complex, positive and negative.
    std::vector<C> roots;
    const int n = 1 + trial % 9;
    while (static_cast<int>(roots.size()) < n) {
      const double mag = std::pow(10.0, lg(rng));
      if (u(rng) > 0.3 || static_cast<int>(roots.size()) + 2 > n) {
        roots.emplace_back(u(rng) > 0 ? mag : -mag, 0.0);
      } else {
        const C z = std::polar(mag, std::acos(u(rng)));
        roots.push_back(z);
        roots.push_back(std::conj(z));
      }
    }
    const Polynomial p = Polynomial::from_roots(roots, std::pow(10.0, lg(rng)));
    const auto fast = positive_real_roots(p);
    std::vector<double> ref;  // the positive real roots it was built from
    for (const auto& z : roots)
      if (z.imag() == 0.0 && z.real() > 0.0) ref.push_back(z.real());
    std::sort(ref.begin(), ref.end());
    // Near-coincident roots are ill-posed for both; compare only well separated sets.
    bool separated = true;
    for (std::size_t i = 0; i < roots.size(); ++i)
      for (std::size_t j = i + 1; j < roots.size(); ++j)
        if (std::abs(roots[i] - roots[j]) < 1e-3 * std::abs(roots[i])) separated = false;
    if (!separated) continue;
    ++checked;
    INFO("trial " << trial << " degree " << p.degree());
    std::ostringstream desc;
    desc.precision(17);
    for (const auto& z : roots) desc << "(" << z.real() << ", " << z.imag() << ") ";
    for (double x : fast) desc << " fast " << x;
    for (double x : ref) desc << " ref " << x;
    INFO("roots " << desc.str());
    REQUIRE(fast.size() == ref.size());
    for (std::size_t i = 0; i < fast.size(); ++i) CHECK(loopsmith::test::close(fast[i], ref[i], 1e-7));
  }
  CHECK(checked > 1000);
}

TEST_CASE("real roots: agree with the eigenvalue solver where that one is well conditioned") {
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int trial = 0; trial < 3000; ++trial) {
    std::vector<double> a(static_cast<std::size_t>(2 + trial % 8));
    for (double& x : a) x = u(rng);
    const Polynomial p = Polynomial::from_ascending(a);
    const auto fast = positive_real_roots(p);
    const auto ref = by_eigenvalues(p);
    // Skip polynomials with nearly double roots, where "real" is decided by rounding.
    bool clustered = false;
    for (const auto& z : p.roots())
      for (const auto& y : p.roots())
        if (z != y && std::abs(z - y) < 1e-4) clustered = true;
    if (clustered) continue;
    REQUIRE(fast.size() == ref.size());
    for (std::size_t i = 0; i < fast.size(); ++i) CHECK(loopsmith::test::close(fast[i], ref[i], 1e-8));
  }
}

TEST_CASE("real roots: coefficients spanning 1e-12 to 1e12") {
  // (x - 1e-6)(x - 1)(x - 1e6) x^0 scaled: coefficients over 24 decades.
  const std::vector<C> roots{{1e-6, 0.0}, {1.0, 0.0}, {1e6, 0.0}};
  const auto r = positive_real_roots(Polynomial::from_roots(roots, 1e-6));
  REQUIRE(r.size() == 3);
  CHECK(r[0] == Approx(1e-6).epsilon(1e-10));
  CHECK(r[1] == Approx(1.0).epsilon(1e-10));
  CHECK(r[2] == Approx(1e6).epsilon(1e-10));
}

TEST_CASE("real roots: Descartes' bound on an interval, by hand and with an uncertain sign") {
  using loopsmith::lti::certified_root_bound;
  using loopsmith::lti::descartes_bound;
  const double inf = std::numeric_limits<double>::infinity();
  // (x - 1)(x - 2)(x - 3), ascending.
  const std::vector<double> p = {-6.0, 11.0, -6.0, 1.0};
  CHECK(descartes_bound(p, 0.0, 10.0) == 3);
  CHECK(descartes_bound(p, 0.0, 1.5) == 1);
  CHECK(descartes_bound(p, 1.5, 2.5) == 1);
  CHECK(descartes_bound(p, 3.5, inf) == 0);
  CHECK(descartes_bound(p, 0.0, 0.5) == 0);
  CHECK(descartes_bound(p, 0.0, inf) == 3);
  // (x - 1)^2 on (1, inf) is t^2: its low coefficients are zeros made by cancellation, of no
  // certain sign.
  CHECK(descartes_bound(std::vector<double>{1.0, -2.0, 1.0}, 1.0, inf) == -1);
  // (x^2 - 2x + 5)(x + 1) = x^3 - x^2 + 3x + 5: two sign changes on (0, inf), no positive root;
  // the -x^2 is covered by 3x and x^3 (2 sqrt(3 * 1) > 1), so the sharpened bound is 0.
  const std::vector<double> q = {5.0, 3.0, -1.0, 1.0};
  CHECK(descartes_bound(q, 0.0, inf) == 2);
  CHECK(certified_root_bound(q, 0.0, inf) == 0);
  // (x^2 - 4x + 4.09)(x + 1): the pair 2 +- 0.3j is near the axis, AM-GM cannot cover -3x^2.
  const std::vector<double> r = {4.09, 0.09, -3.0, 1.0};
  CHECK(certified_root_bound(r, 0.0, inf) == 2);
  CHECK(certified_root_bound(r, 0.0, 1.0) == 0);  // the pair is outside the disk on (0, 1)
  // An odd answer means a root: p on (0, 1.5).
  CHECK(certified_root_bound(p, 0.0, 1.5) == 1);
}

TEST_CASE("real roots: the sharpened Descartes bound never hides a root, against the roots it was built from") {
  // Random polynomials of degree 3 to 12 built from real roots and complex pairs (some near the
  // axis), random intervals whose ends stay clear of the roots: where the bound is 0 the
  // companion matrix finds no real root inside; it is never below the true count and has its
  // parity; and descartes_bound is never below certified_root_bound.
  using loopsmith::lti::certified_root_bound;
  using loopsmith::lti::descartes_bound;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> lg(-1.0, 1.0), u(0.0, 1.0);
  int zeros = 0, sharpened = 0, trials = 0;
  for (int i = 0; i < 3000; ++i) {
    std::vector<C> roots;
    const int pairs = static_cast<int>(u(rng) * 4.0), reals = 1 + static_cast<int>(u(rng) * 5.0);
    for (int k = 0; k < reals; ++k) roots.emplace_back((u(rng) < 0.7 ? 1.0 : -1.0) * std::pow(10.0, lg(rng)), 0.0);
    for (int k = 0; k < pairs; ++k) {
      const double m = std::pow(10.0, lg(rng)), angle = (u(rng) < 0.5 ? 0.05 : 1.0) * u(rng) * 3.0;
      roots.emplace_back(m * std::cos(angle), m * std::sin(angle));
      roots.emplace_back(m * std::cos(angle), -m * std::sin(angle));
    }
    const Polynomial poly = Polynomial::from_roots(roots);
    double lo = std::pow(10.0, 1.2 * lg(rng)), hi = lo * std::pow(10.0, 1.5 * u(rng) + 0.01);
    if (u(rng) < 0.2) lo = 0.0;
    if (u(rng) < 0.2) hi = std::numeric_limits<double>::infinity();
    bool clear = true;
    int inside = 0;
    for (const C& z : roots) {
      if (z.imag() != 0.0 || z.real() <= 0.0) continue;
      const double x = z.real();
      clear = clear && std::abs(x - lo) > 1e-6 * x && (std::isinf(hi) || std::abs(x - hi) > 1e-6 * x);
      inside += x > lo && x < hi;
    }
    if (!clear) continue;
    ++trials;
    const int c = certified_root_bound(poly.ascending(), lo, hi), d = descartes_bound(poly.ascending(), lo, hi);
    INFO("trial " << i << " on (" << lo << ", " << hi << "): " << inside << " roots, bounds " << d << " and " << c);
    if (c < 0) continue;
    CHECK(d >= c);
    CHECK(c >= inside);
    CHECK(c % 2 == inside % 2);
    zeros += c == 0;
    sharpened += c == 0 && d > 0;
  }
  CHECK(trials > 2500);
  CHECK(zeros > 500);
  CHECK(sharpened > 20);  // the AM-GM cover decides cases the rule of signs alone does not
}
