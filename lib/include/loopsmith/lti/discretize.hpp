// Discretization of continuous plants under the zero-order hold: the state-space forms that
// simulations and fits step, and the discrete zeros.
//
// zoh_state_space() discretizes the cascade realization (lti/state_space.hpp): right at any
// degree. zoh_state_space_companion() discretizes the controllable canonical form instead:
// smooth in the transfer function's coefficients, which the time-domain fit's finite
// differences need, and only for its low degrees.
#pragma once

#include <Eigen/Dense>
#include <complex>
#include <vector>

#include "loopsmith/lti/discrete_transfer_function.hpp"
#include "loopsmith/lti/transfer_function.hpp"
#include "loopsmith/lti/zpk.hpp"

namespace loopsmith::lti {

/// Controllable canonical realization of a proper G (monic denominator).
struct CompanionRealization {
  std::vector<double> A;  ///< n x n, row-major
  std::vector<double> B;  ///< n
  std::vector<double> C;  ///< n
  double D = 0.0;
  int n = 0;
};
CompanionRealization companion_realization(const TransferFunction& g);

/// x[k+1] = Phi x[k] + Gamma u[k], y[k] = C x[k] + D u[k].
struct DiscreteStateSpace {
  Eigen::MatrixXd Phi;
  Eigen::VectorXd Gamma;
  Eigen::RowVectorXd C;
  double D = 0.0;
};

/// The exact ZOH discretization at T of a proper G whose input arrives delay_s late.
DiscreteStateSpace zoh_state_space(const TransferFunction& g, double sample_time_s, double delay_s = 0.0);

/// The same from the companion realization (see above).
DiscreteStateSpace zoh_state_space_companion(const TransferFunction& g, double sample_time_s);

/// The finite zeros in z of G under a ZOH at T, and the relative degree of H(z) (the whole
/// samples of delay the hold adds: 1 for a strictly proper G, 0 for a biproper one).
struct ZohZeros {
  std::vector<std::complex<double>> zeros;
  int relative_degree = 0;
};
ZohZeros zoh_zeros(const TransferFunction& g, double sample_time_s);

/// A sampled loop (a Zpk of the scaled w-plane) as polynomials in z, for reference
/// simulations: each root mapped by z = (1 + lambda T/2)/(1 - lambda T/2).
DiscreteTransferFunction to_z(const Zpk& sampled);

}  // namespace loopsmith::lti
