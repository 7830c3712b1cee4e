#include "loopsmith/lti/discretize.hpp"

#include <Eigen/Dense>
#include <cassert>
#include <cmath>

#include "loopsmith/lti/state_space.hpp"
#include "detail/dense.hpp"

namespace loopsmith::lti {

namespace dense = ::loopsmith::detail::dense;

CompanionRealization companion_realization(const TransferFunction& g) {
  assert(g.is_proper());
  const Polynomial& den = g.den();
  const int n = den.degree();
  CompanionRealization ss;
  ss.n = n;
  const double lead = den.leading();
  ss.D = g.num().degree() == n ? g.num()[n] / lead : 0.0;
  ss.A.assign(static_cast<std::size_t>(n * n), 0.0);
  ss.B.assign(static_cast<std::size_t>(n), 0.0);
  ss.C.assign(static_cast<std::size_t>(n), 0.0);
  if (n == 0) return ss;
  // States x_1 .. x_n with x_{i+1} = x_i'; last row carries -a_k / a_n; C from num - D den.
  for (int i = 0; i + 1 < n; ++i) ss.A[static_cast<std::size_t>(i * n + i + 1)] = 1.0;
  for (int k = 0; k < n; ++k) ss.A[static_cast<std::size_t>((n - 1) * n + k)] = -den[k] / lead;
  ss.B[static_cast<std::size_t>(n - 1)] = 1.0;
  for (int k = 0; k < n; ++k) ss.C[static_cast<std::size_t>(k)] = (g.num()[k] - ss.D * den[k]) / lead;
  return ss;
}

DiscreteStateSpace zoh_state_space(const TransferFunction& g, double T, double delay) {
  assert(g.is_proper() && T > 0.0);
  const DiscreteModel d = zoh(realize(zpk(g)), T, delay);
  return {d.Phi, d.Gamma, d.C, d.D};
}

DiscreteStateSpace zoh_state_space_companion(const TransferFunction& g, double T) {
  const CompanionRealization ss = companion_realization(g);
  const int n = ss.n;
  DiscreteStateSpace d;
  d.D = ss.D;
  if (n == 0) return d;
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n + 1, n + 1);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) M(i, j) = ss.A[static_cast<std::size_t>(i * n + j)] * T;
  for (int i = 0; i < n; ++i) M(i, n) = ss.B[static_cast<std::size_t>(i)] * T;
  const Eigen::MatrixXd E = dense::exp(M);
  d.Phi = E.topLeftCorner(n, n);
  d.Gamma = E.topRightCorner(n, 1);
  d.C = Eigen::Map<const Eigen::VectorXd>(ss.C.data(), n).transpose();
  return d;
}

ZohZeros zoh_zeros(const TransferFunction& g, double T) {
  const DiscreteModel d = zoh(realize(zpk(g)), T);
  ZohZeros z;
  z.zeros = invariant_zeros({d.Phi, d.Gamma, d.C, d.D});
  z.relative_degree = d.order() - static_cast<int>(z.zeros.size());
  return z;
}

DiscreteTransferFunction to_z(const Zpk& l) {
  assert(l.sampled());
  const double T = l.sample_time_s;
  using C = std::complex<double>;
  // (lambda - r) = (2/T) ((z - 1)/(z + 1)) - r = ((2/T - r) z - (2/T + r)) / (z + 1).
  std::vector<C> zz, pz;
  C k = std::exp(C(l.log_gain, l.negative ? 3.141592653589793 : 0.0));
  // A root at lambda = 2/T (z at infinity: the ZOH of a strictly proper plant has one) leaves
  // the constant -(4/T) / (z + 1) and no root in z.
  const auto at_infinity = [&](const C& r) { return std::abs(2.0 / T - r) <= 1e-9 * (2.0 / T); };
  for (const C& r : l.zeros) {
    if (at_infinity(r)) {
      k *= -(2.0 / T + r);
      continue;
    }
    zz.push_back((2.0 / T + r) / (2.0 / T - r));
    k *= (2.0 / T - r);
  }
  for (const C& r : l.poles) {
    if (at_infinity(r)) {
      k /= -(2.0 / T + r);
      continue;
    }
    pz.push_back((2.0 / T + r) / (2.0 / T - r));
    k /= (2.0 / T - r);
  }
  // The (z + 1) factors: #poles - #zeros of them in the numerator.
  for (std::size_t i = l.zeros.size(); i < l.poles.size(); ++i) zz.emplace_back(-1.0, 0.0);
  for (std::size_t i = l.poles.size(); i < l.zeros.size(); ++i) pz.emplace_back(-1.0, 0.0);
  return {Polynomial::from_roots(zz, k.real()), Polynomial::from_roots(pz), T};
}

}  // namespace loopsmith::lti
