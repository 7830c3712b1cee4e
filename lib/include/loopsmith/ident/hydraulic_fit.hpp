// fit-plant --hydraulic: a hydraulic joint (model/hydraulic_joint.hpp: the square-root valve, the
// oil's compliance and leakage, the inertia, Karnopp friction on the joint's torque) fitted to
// logs by output error, where a linear plant, or one with friction through compliance
// (fit_time_domain_friction), is the wrong model class: the valve's flow-pressure slope grows
// with the command and damps the joint the more the harder it is driven, and torque friction acts
// on the inertia inside the oil's resonance, not after it. Fitted with either, the plant of a
// hydraulic joint is off by 2-20 % in K and 10-190 % in zeta (measured on sweep sim --rig
// hydraulic logs of the Table 1 plants); the plant this fit writes is the joint's linearization in
// motion (sim/hydraulic_joint.hpp's formula), K / (a s^3 + b s^2 + s).
//
// A position log cannot tell the inertia J from the displacement D: the joint is stepped with
// both 1, which makes the load pressure an acceleration a = D P_L / J and the torques too:
//   da/dt = g u sqrt(1 - sign(u) a / A_s) - k w - lambda a,
//   dw/dt = a - f_c sign(w) - beta w  (stuck while |a| <= f_s),   dtheta/dt = w,
// g = D K_v sqrt(P_s) / (c J), k = D^2 / (c J), lambda = C_l / c, beta = b / J, A_s = D P_s / J
// (the acceleration the supply pressure gives: the torque capacity over J), f = tau / J.
// Parameters: the linearization's K, wn and zeta (ln of each); the leakage's share sigma of the
// damping lambda + beta = 2 zeta wn (which only sticking shows: the pressure builds against the
// leakage alone while the joint is stuck); 1 / A_s (0: a valve without pressure drop); ln f_c
// and ln (f_s / f_c) >= 0; the valve bias and one y0 a log, every log starting at rest with no
// load pressure. The linearization:
//   theta / u = g / (s [(s + lambda)(s + beta) + k]):  K wn^2 = g, wn^2 = k + lambda beta.
#pragma once

#include <vector>

#include "loopsmith/ident/fit.hpp"
#include "loopsmith/model/hydraulic_joint.hpp"
#include "loopsmith/model/plant_fit.hpp"
#include "loopsmith/model/signals.hpp"

namespace loopsmith::ident {

/// The fit's joint of an estimate (J = D = 1; the Karnopp band `stick_velocity`).
model::HydraulicJointParams joint_of(const model::HydraulicEstimate& e, double stick_velocity = 1e-4);

/// The estimate of a joint (J and D divided out): what joint_of inverts.
model::HydraulicEstimate estimate_of(const model::HydraulicJointParams& p);

/// The position a log of the joint would read (y0 + theta[k], before the k-th command is held),
/// the command u[k] + bias held each sample, substeps_per_sample RK4 steps a sample, the stick and
/// breakaway events located inside them (model::HydraulicJoint's locate_events).
std::vector<double> hydraulic_response(const model::HydraulicJointParams& p, const std::vector<double>& u,
                                       double bias_counts, double y0_rad, double sample_time_s,
                                       int substeps_per_sample);

/// Output error with the hydraulic joint (the header's model), from `start` (a linear fit: its
/// K, wn and zeta): the joint without friction, then rounds of a scan of the valve and the
/// friction and Levenberg-Marquardt on every parameter from the best (Jacobian by differences of
/// whole responses, the cores sharing its columns; lib/src/ident/hydraulic_fit.cpp). The
/// plant written is the linearization; `hydraulic` holds the joint; standard deviations as
/// fit_time_domain_friction's, inflated by the residuals' correlation; not converged where the
/// residuals stay correlated beyond kHydraulicFitMaxCorrelation samples (the joint does not
/// explain the log: heavy friction's other minima). Throws UsageError
/// without a log, with logs of other rates, with a structure other than K / (a s^3 + b s^2 + s),
/// a deadzone or the compliance friction asked for too.
model::PlantFit fit_hydraulic_joint(const std::vector<const model::Signals*>& logs, const model::PlantFit& start,
                                    const FitOptions& o);

/// Residuals correlated over more samples than this (fit_support::correlation_time) fail the fit.
inline constexpr double kHydraulicFitMaxCorrelation = 20.0;

/// Levenberg-Marquardt starts in the hydraulic fit's first round from the scan on the linear
/// fit's plant (its best, at frictions 4 times apart; one more from the faster, less damped
/// plants' scan); in each later round one, and one more from the other friction shape where the
/// best joint ended with f_s = f_c, on the ratio's bound.
inline constexpr std::size_t kHydraulicFitStarts = 2;
/// Rounds of scan and starts at most, each from the best joint of the last, while they find lower basins.
inline constexpr int kHydraulicFitRounds = 4;

/// RK4 steps a sample of the fit's joint.
inline constexpr int kHydraulicFitSubsteps = 8;

}  // namespace loopsmith::ident
