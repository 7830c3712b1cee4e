// Balancing before an eigenvalue problem (private to lib/src/lti).
#pragma once

#include <Eigen/Dense>
#include <cmath>

namespace loopsmith::lti::detail {

// Parlett-Reinsch balancing by powers of two (exact): a similarity D^-1 M D whose rows and
// columns have comparable norms, so that the eigenvalues of a companion matrix of a polynomial
// whose coefficients span many decades come out with their digits.
// With scale: the similarity's diagonal D accumulated there (m becomes D^-1 m D).
inline void balance(Eigen::MatrixXd& m, Eigen::VectorXd* scale = nullptr) {
  if (scale) *scale = Eigen::VectorXd::Ones(m.rows());
  const Eigen::Index n = m.rows();
  bool done = false;
  for (int sweep = 0; sweep < 100 && !done; ++sweep) {
    done = true;
    for (Eigen::Index i = 0; i < n; ++i) {
      double c = 0.0, r = 0.0;
      for (Eigen::Index j = 0; j < n; ++j)
        if (j != i) {
          c += std::abs(m(j, i));
          r += std::abs(m(i, j));
        }
      if (c == 0.0 || r == 0.0) continue;
      double f = 1.0;
      const double s = c + r;
      while (c < r / 2.0) c *= 2.0, r /= 2.0, f *= 2.0;
      while (c >= r * 2.0) c /= 2.0, r *= 2.0, f /= 2.0;
      if ((c + r) < 0.95 * s) {
        done = false;
        m.row(i) /= f;
        m.col(i) *= f;
        if (scale) (*scale)(i) *= f;
      }
    }
  }
}


}  // namespace loopsmith::lti::detail
