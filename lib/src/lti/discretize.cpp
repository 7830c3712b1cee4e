#include "loopsmith/lti/discretize.hpp"

#include <Eigen/Dense>
#include <unsupported/Eigen/MatrixFunctions>
#include <cassert>
#include <cmath>
#include <numbers>

namespace loopsmith::lti {

StateSpace realize(const TransferFunction& g) {
  assert(g.is_proper());
  const Polynomial& den = g.den();
  const int n = den.degree();
  StateSpace ss;
  ss.n = n;
  const double lead = den.leading();
  ss.D = g.num().degree() == n ? g.num()[n] / lead : 0.0;
  // num - D den, of degree < n, over the monic denominator.
  ss.A.assign(static_cast<std::size_t>(n * n), 0.0);
  ss.B.assign(static_cast<std::size_t>(n), 0.0);
  ss.C.assign(static_cast<std::size_t>(n), 0.0);
  if (n == 0) return ss;
  // States x_1 .. x_n with x_{i+1} = x_i'; last row carries -a_k / a_n.
  for (int i = 0; i + 1 < n; ++i) ss.A[static_cast<std::size_t>(i * n + i + 1)] = 1.0;
  for (int k = 0; k < n; ++k) ss.A[static_cast<std::size_t>((n - 1) * n + k)] = -den[k] / lead;
  ss.B[static_cast<std::size_t>(n - 1)] = 1.0;
  for (int k = 0; k < n; ++k) ss.C[static_cast<std::size_t>(k)] = (g.num()[k] - ss.D * den[k]) / lead;
  return ss;
}

WPlaneTransferFunction tustin_w_plane(const TransferFunction& g, double T) {
  const double c = 2.0 / T;
  return {g.num().scaled_argument(c), g.den().scaled_argument(c), T};
}

namespace {

using Eigen::MatrixXcd;
using Eigen::MatrixXd;
using Eigen::VectorXcd;
using Eigen::VectorXd;

// Coefficients of a polynomial of degree < N from its values at v_k = rho exp(j(2 pi k + 1/2)/N).
std::vector<double> inverse_dft(const std::vector<std::complex<double>>& f, double rho) {
  const int N = static_cast<int>(f.size());
  std::vector<double> c(static_cast<std::size_t>(N));
  for (int m = 0; m < N; ++m) {
    std::complex<double> s = 0.0;
    for (int k = 0; k < N; ++k) {
      const double th = -2.0 * std::numbers::pi * (k + 0.5) * m / N;
      s += f[static_cast<std::size_t>(k)] * std::polar(1.0, th);
    }
    c[static_cast<std::size_t>(m)] = (s / static_cast<double>(N)).real() / std::pow(rho, m);
  }
  return c;
}

}  // namespace

WPlaneTransferFunction zoh_w_plane(const TransferFunction& g, double T) {
  assert(g.is_proper() && T > 0.0);
  const StateSpace ss = realize(g);
  const int n = ss.n;
  if (n == 0) return {Polynomial::constant(ss.D), Polynomial::constant(1.0), T};

  MatrixXd A(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) A(i, j) = ss.A[static_cast<std::size_t>(i * n + j)];
  VectorXd B = Eigen::Map<const VectorXd>(ss.B.data(), n);
  VectorXd C = Eigen::Map<const VectorXd>(ss.C.data(), n);

  MatrixXd M = MatrixXd::Zero(2 * n, 2 * n);
  M.topLeftCorner(n, n) = A * T;
  M.topRightCorner(n, n) = MatrixXd::Identity(n, n) * T;
  const MatrixXd E = M.exp();
  const MatrixXd Phi = E.topLeftCorner(n, n);
  const MatrixXd Psi = E.topRightCorner(n, n);
  const MatrixXd ImPhi = -(A * Psi);  // I - Phi, without cancellation
  const MatrixXd IpPhi = MatrixXd::Identity(n, n) + Phi;
  const VectorXcd Gamma = (Psi * B).cast<std::complex<double>>();
  const VectorXcd Cc = C.cast<std::complex<double>>();

  const int N = n + 1;
  double rho = 1.0;
  std::vector<std::complex<double>> fd(static_cast<std::size_t>(N)), fn(static_cast<std::size_t>(N));
  for (int attempt = 0; attempt < 8; ++attempt) {
    bool ok = true;
    for (int k = 0; k < N; ++k) {
      const std::complex<double> v = std::polar(rho, 2.0 * std::numbers::pi * (k + 0.5) / N);
      const MatrixXcd X = ImPhi.cast<std::complex<double>>() + v * IpPhi.cast<std::complex<double>>();
      Eigen::PartialPivLU<MatrixXcd> lu(X);
      const std::complex<double> det = lu.determinant();
      if (!(std::abs(det) > 1e-200)) {
        ok = false;
        break;
      }
      const std::complex<double> cxg = Cc.dot(lu.solve(Gamma));  // C is real: dot() conjugates nothing
      fd[static_cast<std::size_t>(k)] = det;
      fn[static_cast<std::size_t>(k)] = (1.0 - v) * det * cxg + ss.D * det;
    }
    if (ok) break;
    rho *= 0.87;
  }
  std::vector<double> den = inverse_dft(fd, rho);
  std::vector<double> num = inverse_dft(fn, rho);
  // Poles at s = 0 are poles at z = 1, v = 0, exactly; a zero of G at s = 0 gives H(1) = 0.
  const int m0 = g.den().roots_at_origin() - g.num().roots_at_origin();
  for (int k = 0; k < m0 && k < N; ++k) den[static_cast<std::size_t>(k)] = 0.0;
  if (g.num().roots_at_origin() > 0) num[0] = 0.0;
  // Degrees: den has degree n (leading det(I + Phi) != 0); drop round-off beyond.
  Polynomial pd = Polynomial::from_ascending(std::move(den));
  Polynomial pn = Polynomial::from_ascending(std::move(num));
  const double scale = 1.0 / pd.leading();
  return {pn * scale, pd * scale, T};
}

DiscreteStateSpace zoh_state_space(const TransferFunction& g, double T) {
  const StateSpace ss = realize(g);
  const int n = ss.n;
  DiscreteStateSpace d;
  d.D = ss.D;
  if (n == 0) return d;
  MatrixXd A(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) A(i, j) = ss.A[static_cast<std::size_t>(i * n + j)];
  MatrixXd M = MatrixXd::Zero(n + 1, n + 1);
  M.topLeftCorner(n, n) = A * T;
  for (int i = 0; i < n; ++i) M(i, n) = ss.B[static_cast<std::size_t>(i)] * T;
  const MatrixXd E = M.exp();
  d.Phi = E.topLeftCorner(n, n);
  d.Gamma = E.topRightCorner(n, 1);
  d.C = Eigen::Map<const VectorXd>(ss.C.data(), n).transpose();
  return d;
}

DiscreteTransferFunction c2d_tustin(const TransferFunction& g, double T) {
  return tustin_w_plane(g, T).to_z();
}

DiscreteTransferFunction c2d_zoh(const TransferFunction& g, double T) { return zoh_w_plane(g, T).to_z(); }

}  // namespace loopsmith::lti
