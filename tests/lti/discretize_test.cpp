#include "loopsmith/lti/discretize.hpp"

#include <catch2/catch.hpp>
#include <numbers>

#include "test_util.hpp"

using namespace loopsmith::lti;
using C = std::complex<double>;

using loopsmith::test::zoh_third_order_by_hand;

TEST_CASE("ZOH: first-order lag matches its closed form") {
  const double a = 3.0;
  const double T = 0.05;
  const TransferFunction g(Polynomial{a}, Polynomial{1.0, a});
  const auto h = c2d_zoh(g, T);
  const double e = std::exp(-a * T);
  for (double w : {0.1, 1.0, 10.0, 50.0}) {
    const C z = std::polar(1.0, w * T);
    const C expected = (1.0 - e) / (z - e);
    CHECK(std::abs(h.at(w) - expected) <= 1e-12 * std::abs(expected));
  }
}

TEST_CASE("ZOH: integrator and double integrator") {
  const double T = 1.0 / 120.0;
  const auto h1 = c2d_zoh(TransferFunction(Polynomial{1.0}, Polynomial{1.0, 0.0}), T);
  const auto h2 = c2d_zoh(TransferFunction(Polynomial{1.0}, Polynomial{1.0, 0.0, 0.0}), T);
  for (double w : {0.5, 5.0, 200.0}) {
    const C z = std::polar(1.0, w * T);
    const C e1 = T / (z - 1.0);
    const C e2 = T * T * (z + 1.0) / (2.0 * (z - 1.0) * (z - 1.0));
    CHECK(std::abs(h1.at(w) - e1) <= 1e-11 * std::abs(e1));
    CHECK(std::abs(h2.at(w) - e2) <= 1e-10 * std::abs(e2));
  }
  // The pole at z = 1 is exact in the w-plane.
  const auto w2 = zoh_w_plane(TransferFunction(Polynomial{1.0}, Polynomial{1.0, 0.0, 0.0}), T);
  CHECK(w2.den().roots_at_origin() == 2);
}

TEST_CASE("ZOH: the Table 1 plants at 120 Hz match the partial-fraction form") {
  const double T = 1.0 / 120.0;
  struct P { double K, a, b; };
  for (const P& p : {P{0.0005311, 0.0007501, 0.01935}, P{0.0006001, 0.0007029, 0.007587},
                     P{0.0004086, 0.0006057, 0.02369}, P{0.0005094, 0.0004542, 0.01264}}) {
    const TransferFunction g(Polynomial{p.K}, Polynomial{p.a, p.b, 1.0, 0.0});
    const auto wplane = zoh_w_plane(g, T);
    const auto zform = wplane.to_z();
    for (double w : {0.01, 0.3, 3.0, 30.0, 36.0, 150.0, 370.0}) {
      const C z = std::polar(1.0, w * T);
      const C expected = zoh_third_order_by_hand(p.K, p.a, p.b, T, z);
      CHECK(std::abs(wplane.at(w) - expected) <= 1e-9 * std::abs(expected));
      CHECK(std::abs(zform.at(w) - expected) <= 1e-6 * std::abs(expected));
    }
    // DC behaviour: the velocity gain survives sampling, (z - 1) H(z) / T -> K at z = 1.
    const C z = std::polar(1.0, 1e-6 * T);
    CHECK(std::abs((z - 1.0) * wplane.at(1e-6) / T - p.K) <= 1e-6 * p.K);
  }
}

TEST_CASE("Tustin: a first-order section matches the bilinear map worked by hand") {
  // 1/(s + a) with s = (2/T)(z-1)/(z+1): T (z + 1) / ((2 + aT) z - (2 - aT)).
  const double a = 0.06;
  const double T = 1.0 / 120.0;
  const auto h = c2d_tustin(TransferFunction(Polynomial{1.0}, Polynomial{1.0, a}), T);
  for (double w : {0.001, 0.06, 1.0, 100.0, 370.0}) {
    const C z = std::polar(1.0, w * T);
    const C expected = T * (z + 1.0) / ((2.0 + a * T) * z - (2.0 - a * T));
    CHECK(std::abs(h.at(w) - expected) <= 1e-9 * std::abs(expected));
  }
  // The w-plane form is exact: G(2v/T).
  const auto hw = tustin_w_plane(TransferFunction(Polynomial{1.0}, Polynomial{1.0, a}), T);
  const C v(0.0, std::tan(0.5 * 1.0 * T));
  CHECK(std::abs(hw(v) - 1.0 / (2.0 * v / T + a)) <= 1e-15 * std::abs(1.0 / (2.0 * v / T + a)));
}

TEST_CASE("realize: the state-space realization reproduces G") {
  const TransferFunction g(Polynomial{2.0, 3.0, 1.0}, Polynomial{1.0, 4.0, 5.0, 2.0});
  const auto ss = realize(g);
  REQUIRE(ss.n == 3);
  // G(s) = C (sI - A)^-1 B + D at a test point, by solving the 3x3 system with Cramer-free
  // substitution: x = (sI - A)^-1 B for the companion form is [1, s, s^2] / den(s).
  const C s(0.3, 1.7);
  const C den = g.den()(s) / g.den().leading();
  C y = ss.D;
  C x = 1.0 / den;
  for (int k = 0; k < 3; ++k) {
    y += ss.C[static_cast<std::size_t>(k)] * x;
    x *= s;
  }
  CHECK(std::abs(y - g(s)) <= 1e-12 * std::abs(g(s)));
}
