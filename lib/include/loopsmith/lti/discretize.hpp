// Discretization of continuous transfer functions at a sample time T.
//
// - Tustin: s = (2/T)(z - 1)/(z + 1); in the w-plane simply s = 2v/T, exact.
// - Zero-order hold: H(z) = (1 - 1/z) Z{G(s)/s}, the plant as a sampled rig sees it through
//   its DAC. Computed from a state-space realization (A, B, C, D): with Phi = exp(AT) and
//   Psi = int_0^T exp(As) ds (from one matrix exponential of [[A, I], [0, 0]] T),
//   Gamma = Psi B and Phi - I = A Psi without cancellation, and in the w-plane
//     H(v) = (1 - v) C X(v)^-1 Gamma + D,   X(v) = (I - Phi) + v (I + Phi),
//   whose numerator and denominator det X(v) are sampled on a circle and recovered by an
//   inverse DFT (well conditioned: the DFT is unitary). Poles of G at s = 0 map to v = 0
//   exactly.
#pragma once

#include <Eigen/Dense>

#include "loopsmith/lti/discrete_transfer_function.hpp"
#include "loopsmith/lti/transfer_function.hpp"

namespace loopsmith::lti {

WPlaneTransferFunction tustin_w_plane(const TransferFunction& g, double sample_time_s);
WPlaneTransferFunction zoh_w_plane(const TransferFunction& g, double sample_time_s);

DiscreteTransferFunction c2d_tustin(const TransferFunction& g, double sample_time_s);
DiscreteTransferFunction c2d_zoh(const TransferFunction& g, double sample_time_s);

/// Controllable canonical realization of a proper G (monic denominator).
struct StateSpace {
  std::vector<double> A;  ///< n x n, row-major
  std::vector<double> B;  ///< n
  std::vector<double> C;  ///< n
  double D = 0.0;
  int n = 0;
};
StateSpace realize(const TransferFunction& g);

/// The exact ZOH discretization of a realization: x[k+1] = Phi x[k] + Gamma u[k],
/// y[k] = C x[k] + D u[k], Phi = exp(AT), Gamma = int_0^T exp(As) ds B.
struct DiscreteStateSpace {
  Eigen::MatrixXd Phi;
  Eigen::VectorXd Gamma;
  Eigen::RowVectorXd C;
  double D = 0.0;
};
DiscreteStateSpace zoh_state_space(const TransferFunction& g, double sample_time_s);

}  // namespace loopsmith::lti
