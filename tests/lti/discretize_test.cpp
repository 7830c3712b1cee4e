// Zero-order-hold and Tustin discretizations against closed forms worked by hand, and the
// realizations they are made from.
#include "loopsmith/lti/discretize.hpp"

#include <catch2/catch.hpp>
#include <numbers>
#include <random>

#include "detail/dense.hpp"  // Eigen's exponential and LU, instantiated once by the library
#include "loopsmith/lti/state_space.hpp"
#include "test_util.hpp"

using namespace loopsmith::lti;
using C = std::complex<double>;

using loopsmith::test::zoh_third_order_by_hand;

namespace {

// H(z) of a discrete model at z = e^{j om T}, by a direct solve of ((z - 1) I - (Phi - I)) x = Gamma
// (z - 1 = 2j sin(om T / 2) e^{j om T / 2}: Phi itself, 1 - 1e-5 at a 1 rad/s mode sampled at
// 100 kHz, has lost the digits the solve needs).
C discrete_at(const DiscreteModel& d, double omT) {
  const int n = d.order();
  const C zm1 = C(0.0, 2.0 * std::sin(0.5 * omT)) * std::polar(1.0, 0.5 * omT);
  const Eigen::VectorXcd x =
      (zm1 * Eigen::MatrixXcd::Identity(n, n) - d.PhiMinusI.cast<C>()).partialPivLu().solve(d.Gamma.cast<C>());
  C y = d.D;
  for (int i = 0; i < n; ++i) y += d.C(i) * x(i);
  return y;
}

}  // namespace

TEST_CASE("ZOH: first-order lag matches its closed form") {
  const double a = 3.0;
  const double T = 0.05;
  const TransferFunction g(Polynomial{a}, Polynomial{1.0, a});
  const Zpk h = sampled_plant(zpk(g), T);
  const double e = std::exp(-a * T);
  for (double w : {0.1, 1.0, 10.0, 50.0}) {
    const C z = std::polar(1.0, w * T);
    const C expected = (1.0 - e) / (z - e);
    CHECK(std::abs(h.at(w) - expected) <= 1e-13 * std::abs(expected));
  }
}

TEST_CASE("ZOH: a fractional input delay matches the modified z-transform worked by hand") {
  // 1/(s + a) with its input tau = q T + r late: x[k+1] = e^{-aT} x[k] + G_b u[k-q] + G_a u[k-q-1],
  // G_b = (1 - e^{-a(T-r)})/a, G_a = (e^{-a(T-r)} - e^{-aT})/a.
  const double a = 2.0, T = 0.01;
  for (const double tau : {0.0, 0.004, 0.01, 0.013, 0.0371}) {
    INFO("tau = " << tau);
    const int q = static_cast<int>(std::floor(tau / T + 1e-12));
    const double r = tau - q * T;
    const double Gb = (1.0 - std::exp(-a * (T - r))) / a, Ga = (std::exp(-a * (T - r)) - std::exp(-a * T)) / a;
    const Zpk g = zpk(TransferFunction(Polynomial{1.0}, Polynomial{1.0, a}));
    const DiscreteModel d = zoh(realize(g), T, tau);
    const Zpk w = sampled_plant(g, T, tau);
    for (double om : {0.3, 3.0, 30.0, 200.0}) {
      const C z = std::polar(1.0, om * T);
      const C expected = (Gb * std::pow(z, -q) + Ga * std::pow(z, -q - 1)) / (z - std::exp(-a * T));
      CHECK(std::abs(discrete_at(d, om * T) - expected) <= 1e-12 * std::abs(expected));
      CHECK(std::abs(w.at(om) - expected) <= 1e-11 * std::abs(expected));
    }
  }
}

TEST_CASE("ZOH: integrator and double integrator") {
  const double T = 1.0 / 120.0;
  const Zpk h1 = sampled_plant(zpk(TransferFunction(Polynomial{1.0}, Polynomial{1.0, 0.0})), T);
  const Zpk h2 = sampled_plant(zpk(TransferFunction(Polynomial{1.0}, Polynomial{1.0, 0.0, 0.0})), T);
  for (double w : {0.5, 5.0, 200.0}) {
    const C z = std::polar(1.0, w * T);
    const C e1 = T / (z - 1.0);
    const C e2 = T * T * (z + 1.0) / (2.0 * (z - 1.0) * (z - 1.0));
    CHECK(std::abs(h1.at(w) - e1) <= 1e-13 * std::abs(e1));
    CHECK(std::abs(h2.at(w) - e2) <= 1e-13 * std::abs(e2));
  }
  // The poles at z = 1 are exact in the w-plane.
  int at_origin = 0;
  for (const C& p : h2.poles) at_origin += p == C(0.0);
  CHECK(at_origin == 2);
}

TEST_CASE("ZOH: the Table 1 plants at 120 Hz match the partial-fraction form") {
  const double T = 1.0 / 120.0;
  struct P { double K, a, b; };
  for (const P& p : {P{0.0005311, 0.0007501, 0.01935}, P{0.0006001, 0.0007029, 0.007587},
                     P{0.0004086, 0.0006057, 0.02369}, P{0.0005094, 0.0004542, 0.01264}}) {
    const TransferFunction g(Polynomial{p.K}, Polynomial{p.a, p.b, 1.0, 0.0});
    const Zpk wplane = sampled_plant(zpk(g), T);
    const auto zform = to_z(wplane);
    for (double w : {0.01, 0.3, 3.0, 30.0, 36.0, 150.0, 370.0}) {
      const C z = std::polar(1.0, w * T);
      const C expected = zoh_third_order_by_hand(p.K, p.a, p.b, T, z);
      CHECK(std::abs(wplane.at(w) - expected) <= 1e-12 * std::abs(expected));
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
  const Zpk h = tustin(zpk(TransferFunction(Polynomial{1.0}, Polynomial{1.0, a})), T);
  for (double w : {0.001, 0.06, 1.0, 100.0, 370.0}) {
    const C z = std::polar(1.0, w * T);
    const C expected = T * (z + 1.0) / ((2.0 + a * T) * z - (2.0 - a * T));
    // The reference itself: (2 + aT) z - (2 - aT) near z = 1 is 2 (z - 1) + aT (z + 1), of size
    // 1e-3 from terms of size 2, rounded each to 2e-16: 1e-12 is its precision.
    INFO("w = " << w << ", relative error " << std::abs(h.at(w) - expected) / std::abs(expected));
    CHECK(std::abs(h.at(w) - expected) <= 1e-12 * std::abs(expected));
  }
  // Prewarped at w_p, the response at w_p is the continuous one exactly.
  const double wp = 30.0;
  const Zpk hp = tustin(zpk(TransferFunction(Polynomial{1.0}, Polynomial{1.0, a})), T, wp);
  const C exact = 1.0 / (C(0.0, wp) + a);
  CHECK(std::abs(hp.at(wp) - exact) <= 1e-13 * std::abs(exact));
}

TEST_CASE("realize: the companion and the cascade realizations reproduce G") {
  const TransferFunction g(Polynomial{2.0, 3.0, 1.0}, Polynomial{1.0, 4.0, 5.0, 2.0});
  const auto ss = companion_realization(g);
  REQUIRE(ss.n == 3);
  // For the companion form x = (sI - A)^-1 B is [1, s, s^2] / den(s).
  const C s(0.3, 1.7);
  const C den = g.den()(s) / g.den().leading();
  C y = ss.D;
  C x = 1.0 / den;
  for (int k = 0; k < 3; ++k) {
    y += ss.C[static_cast<std::size_t>(k)] * x;
    x *= s;
  }
  CHECK(std::abs(y - g(s)) <= 1e-12 * std::abs(g(s)));
  CHECK(std::abs(evaluate(realize(zpk(g)), s) - g(s)) <= 1e-13 * std::abs(g(s)));
}

TEST_CASE("realize: the cascade of a degree-20 plant with modes from 1 to 10^4 rad/s keeps its digits") {
  // Built from its roots, evaluated against the product of its factors.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 4.0), zeta(0.005, 0.5);
  for (int trial = 0; trial < 20; ++trial) {
    Zpk l;
    for (int i = 0; i < 10; ++i) {
      const double w = std::pow(10.0, u(rng)), z = zeta(rng);
      const C p(-z * w, w * std::sqrt(1.0 - z * z));
      l.poles.push_back(p);
      l.poles.push_back(std::conj(p));
    }
    for (int i = 0; i < 4; ++i) {
      const double w = std::pow(10.0, u(rng));
      l.zeros.emplace_back(-w, 0.0);
    }
    l.zeros.emplace_back(-0.7, 3.0);
    l.zeros.emplace_back(-0.7, -3.0);
    l.log_gain = 37.0;
    const auto s = realize(l);
    for (const double w : {0.1, 1.0, 30.0, 1e3, 2e4}) {
      const C lam(0.0, w);
      CHECK(std::abs(evaluate(s, lam) / l(lam) - 1.0) <= 1e-10);
    }
    // Sampled, against the same cascade held at T in long double (the augmented exponential
    // exp([[A T, I T], [0, 0]]) = [[Phi, Psi], [0, I]], Phi - I = A Psi, Gamma = Psi B, the
    // response solved from (z - 1) I - (Phi - I)): 64-bit mantissas, where double is the question.
    using LD = long double;
    using MLD = Eigen::Matrix<LD, Eigen::Dynamic, Eigen::Dynamic>;
    using CLD = std::complex<LD>;
    const int n = s.order();
    for (const double T : {1e-5, 1.0 / 120.0}) {
      MLD M = MLD::Zero(2 * n, 2 * n);
      M.topLeftCorner(n, n) = s.A.cast<LD>() * static_cast<LD>(T);
      M.topRightCorner(n, n) = MLD::Identity(n, n) * static_cast<LD>(T);
      const MLD Psi = loopsmith::detail::dense::exp(M).topRightCorner(n, n);
      const MLD PhiMinusI = s.A.cast<LD>() * Psi;
      const Eigen::Matrix<LD, Eigen::Dynamic, 1> Gamma = Psi * s.B.cast<LD>();
      const Zpk w = sampled_plant(l, T);
      for (const double om : {0.3, 30.0, 3e3, 1e5}) {
        if (om * T > 3.0) continue;
        const LD h = static_cast<LD>(0.5 * om * T);
        const CLD zm1 = CLD(0.0L, 2.0L * std::sin(h)) * std::polar(1.0L, h);
        const Eigen::Matrix<CLD, Eigen::Dynamic, 1> x =
            loopsmith::detail::dense::lu_solve(
                Eigen::Matrix<CLD, Eigen::Dynamic, Eigen::Dynamic>(
                    zm1 * Eigen::Matrix<CLD, Eigen::Dynamic, Eigen::Dynamic>::Identity(n, n) - PhiMinusI.cast<CLD>()),
                Eigen::Matrix<CLD, Eigen::Dynamic, 1>(Gamma.cast<CLD>()));
        CLD ref = static_cast<LD>(s.D);
        for (int k = 0; k < n; ++k) ref += static_cast<LD>(s.C(k)) * x(k);
        const C expected(static_cast<double>(ref.real()), static_cast<double>(ref.imag()));
        // Measured (the exponential taken in long double and rounded, the cascade balanced): the
        // discrete model and its w-plane form within 1e-10 of the long double reference, the
        // factored form within 1.1e-10 (a double exponential of the unbalanced cascade was 1e-7
        // off here, and 3e-3 on a degree-11 plant at 8 kHz).
        INFO("T = " << T << ", om = " << om);
        CHECK(std::abs(discrete_at(zoh(s, T), om * T) / expected - 1.0) <= 1e-10);
        CHECK(std::abs(w.at(om) / expected - 1.0) <= 1e-9);
        const C lam(0.0, (2.0 / T) * std::tan(0.5 * om * T));
        CHECK(std::abs(evaluate(w_plane(zoh(s, T), T), lam) / expected - 1.0) <= 1e-10);
      }
    }
  }
}
