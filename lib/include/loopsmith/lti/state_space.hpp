// State-space forms that keep their digits at any degree: the realization a simulation steps,
// the exact zero-order-hold discretization of a plant (with a transport delay of any length,
// whole or fractional samples), and the sampled loop's factored form in the scaled w-plane.
//
// - realize(Zpk): a cascade of first- and second-order real sections, each in a well-scaled form
//   (a complex pole pair as [[sigma, omega], [-omega, sigma]]), the gain spread over the sections.
//   A companion (controllable canonical) form of a degree-20 plant with resonances from 1 to
//   10^4 rad/s has entries spanning 10^80 and its exponential is garbage; the cascade's are the
//   roots themselves.
// - zoh(): Phi = exp(A T), Gamma = Psi(T) B with Psi(t) = int_0^t exp(A s) ds, from one matrix
//   exponential of [[A t, I t], [0, 0]] per time needed, and Phi - I = A Psi(T) without
//   cancellation (a 0.06 rad/s pole at 1 MHz is 1 - 6e-8 in z). A delay tau = q T + r adds q
//   (or q + 1) states holding past commands, the input of each period split at r (the modified
//   z-transform in state space).
// - sampled_plant(): the ZOH plant as a loop at T sees it, as a Zpk in lambda = (2/T)(z-1)/(z+1):
//   poles mapped exactly from the continuous ones (lambda = (2/T) tanh(p T / 2)), delay states at
//   lambda = -2/T, zeros as the invariant zeros of the w-plane system (a generalized eigenvalue
//   problem), the gain matched at a point.
#pragma once

#include <Eigen/Dense>
#include <complex>
#include <vector>

#include "loopsmith/lti/transfer_function.hpp"
#include "loopsmith/lti/zpk.hpp"

namespace loopsmith::lti {

struct StateSpaceModel {
  Eigen::MatrixXd A;
  Eigen::VectorXd B;
  Eigen::RowVectorXd C;
  double D = 0.0;
  int order() const noexcept { return static_cast<int>(A.rows()); }
};

/// The cascade realization of a proper rational Zpk (no continuous delay).
StateSpaceModel realize(const Zpk& l);

/// A discrete system x[k+1] = Phi x[k] + Gamma u[k], y[k] = C x[k] + D u[k], with Phi - I kept.
struct DiscreteModel {
  Eigen::MatrixXd Phi;
  Eigen::MatrixXd PhiMinusI;  ///< Phi - I, computed without cancellation
  Eigen::VectorXd Gamma;
  Eigen::RowVectorXd C;
  double D = 0.0;
  int order() const noexcept { return static_cast<int>(Phi.rows()); }
};

/// Exact zero-order-hold discretization at T of a continuous system whose input arrives delay_s
/// late (delay_s >= 0; whole and fractional samples alike).
DiscreteModel zoh(const StateSpaceModel& s, double sample_time_s, double delay_s = 0.0);

/// The discrete system in the scaled w-plane: A_w = (2/T)(I + Phi)^-1 (Phi - I),
/// B_w = (I + Phi)^-1 Gamma, C_w = (4/T) C (I + Phi)^-1, D_w = D - C (I + Phi)^-1 Gamma; its
/// transfer function at lambda equals the discrete one at z = (1 + lambda T/2)/(1 - lambda T/2).
StateSpaceModel w_plane(const DiscreteModel& d, double sample_time_s);

/// The plant under a zero-order hold at T with its input delay, as a Zpk of the scaled w-plane.
Zpk sampled_plant(const Zpk& continuous_plant, double sample_time_s, double delay_s = 0.0);

/// Eigenvalues of A after balancing (`balanced = false`: of A as it is). The library's one
/// instantiation of Eigen's real eigensolver: polynomial roots and Floquet multipliers come here.
std::vector<std::complex<double>> eigenvalues(const Eigen::MatrixXd& A, bool balanced = true);

/// The invariant zeros of a SISO system: the finite generalized eigenvalues of
/// [[A, B], [C, D]] - lambda [[I, 0], [0, 0]].
std::vector<std::complex<double>> invariant_zeros(const StateSpaceModel& s);

/// C (lambda I - A)^-1 B + D.
std::complex<double> evaluate(const StateSpaceModel& s, std::complex<double> lambda);

/// The Zpk of a state-space model: poles given (exact when known), zeros from the pencil, the
/// gain matched at a point of the axis away from every root.
Zpk zpk_of(const StateSpaceModel& s, std::vector<std::complex<double>> poles, double sample_time_s);

/// a + b, for two Zpk of the same axis (parallel connection; zeros from the pencil).
Zpk parallel(const Zpk& a, const Zpk& b);

/// Poles of the loop under unity negative feedback (eigenvalues of A - B C / (1 + D)); empty and
/// false when 1 + D vanishes (an improper closed loop).
bool closed_loop_poles(const Zpk& loop, std::vector<std::complex<double>>* poles);

}  // namespace loopsmith::lti
