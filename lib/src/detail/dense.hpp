// Eigen's dense decompositions, instantiated once for the whole library (private to lib/src).
//
// Each of these is a large template (the QZ of a generalized eigenproblem alone compiles for a
// minute under the sanitizers) that several files would otherwise instantiate each for itself.
// dense.cpp holds the one instantiation of each; it contains nothing but the calls into Eigen,
// which is why the sanitizer build may compile it without UBSan (lib/CMakeLists.txt). The
// results are those of the same Eigen expressions written in place: the functions only move
// where they are compiled.
#pragma once

#include <Eigen/Core>
#include <complex>

namespace loopsmith::detail::dense {

template <class S>
using Mat = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
template <class S>
using Vec = Eigen::Matrix<S, Eigen::Dynamic, 1>;

/// Eigenvalues of a real matrix as it is (no balancing), without eigenvectors.
Vec<std::complex<double>> eigenvalues(const Mat<double>& a);

/// The generalized eigenvalues alpha(i) / beta(i) of the pencil (m, n), without eigenvectors.
template <class S>
struct PencilEigenvalues {
  Vec<std::complex<S>> alphas;
  Vec<S> betas;
};
PencilEigenvalues<double> generalized_eigenvalues(const Mat<double>& m, const Mat<double>& n);
PencilEigenvalues<long double> generalized_eigenvalues(const Mat<long double>& m, const Mat<long double>& n);

/// The matrix exponential exp(m) (scaling and squaring with Pade approximants).
Mat<double> exp(const Mat<double>& m);
Mat<long double> exp(const Mat<long double>& m);

/// a^-1 b by LU with partial pivoting.
Mat<double> lu_solve(const Mat<double>& a, const Mat<double>& b);
Mat<long double> lu_solve(const Mat<long double>& a, const Mat<long double>& b);
Vec<std::complex<double>> lu_solve(const Mat<std::complex<double>>& a, const Vec<std::complex<double>>& b);
Vec<std::complex<long double>> lu_solve(const Mat<std::complex<long double>>& a, const Vec<std::complex<long double>>& b);

/// The least-squares solution of a x = b by Householder QR with column pivoting.
Vec<double> least_squares(const Mat<double>& a, const Vec<double>& b);

/// A symmetric matrix's eigenvalues (ascending) and orthonormal eigenvectors (columns), by the
/// self-adjoint solver (m's lower triangle is read).
struct SymmetricEigen {
  Vec<double> values;
  Mat<double> vectors;
};
SymmetricEigen symmetric_eigen(const Mat<double>& m);

/// s m^+, the pseudo-inverse by the SVD: singular values at or below rel_tol times the largest
/// are taken as zero (their directions get no inverse, not an infinite one).
Mat<double> scaled_pseudo_inverse(const Mat<double>& m, double s, double rel_tol);

}  // namespace loopsmith::detail::dense
