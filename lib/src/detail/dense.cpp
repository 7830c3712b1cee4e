#include "detail/dense.hpp"

#include <Eigen/Dense>
#include <unsupported/Eigen/MatrixFunctions>

namespace loopsmith::detail::dense {

Vec<std::complex<double>> eigenvalues(const Mat<double>& a) {
  Eigen::EigenSolver<Mat<double>> es(a, false);
  return es.eigenvalues();
}

namespace {

template <class S>
PencilEigenvalues<S> pencil(const Mat<S>& m, const Mat<S>& n) {
  Eigen::GeneralizedEigenSolver<Mat<S>> ges(m, n, false);
  return {ges.alphas(), ges.betas()};
}

}  // namespace

PencilEigenvalues<double> generalized_eigenvalues(const Mat<double>& m, const Mat<double>& n) { return pencil(m, n); }
PencilEigenvalues<long double> generalized_eigenvalues(const Mat<long double>& m, const Mat<long double>& n) {
  return pencil(m, n);
}

Mat<double> exp(const Mat<double>& m) { return m.exp(); }
Mat<long double> exp(const Mat<long double>& m) { return m.exp(); }

Mat<double> lu_solve(const Mat<double>& a, const Mat<double>& b) { return a.partialPivLu().solve(b); }
Mat<long double> lu_solve(const Mat<long double>& a, const Mat<long double>& b) { return a.partialPivLu().solve(b); }
Vec<std::complex<double>> lu_solve(const Mat<std::complex<double>>& a, const Vec<std::complex<double>>& b) {
  return a.partialPivLu().solve(b);
}
Vec<std::complex<long double>> lu_solve(const Mat<std::complex<long double>>& a, const Vec<std::complex<long double>>& b) {
  return a.partialPivLu().solve(b);
}

Vec<double> least_squares(const Mat<double>& a, const Vec<double>& b) { return a.colPivHouseholderQr().solve(b); }

SymmetricEigen symmetric_eigen(const Mat<double>& m) {
  const Eigen::SelfAdjointEigenSolver<Mat<double>> es(m);
  return {es.eigenvalues(), es.eigenvectors()};
}

Mat<double> scaled_pseudo_inverse(const Mat<double>& m, double s, double rel_tol) {
  const Eigen::JacobiSVD<Mat<double>> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Vec<double> inv = svd.singularValues();
  const double tol = inv.size() ? inv[0] * rel_tol : 0.0;
  for (Eigen::Index i = 0; i < inv.size(); ++i) inv[i] = inv[i] > tol ? 1.0 / inv[i] : 0.0;
  return s * svd.matrixV() * inv.asDiagonal() * svd.matrixU().transpose();
}

}  // namespace loopsmith::detail::dense
