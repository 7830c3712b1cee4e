// What the plant fits share (fit.cpp, friction_fit.cpp, hydraulic_fit.cpp; private to lib/src): the parameter
// vector's layout, Ceres' options, the verdict, the covariance and the figures derived from theta.
#pragma once

#include <Eigen/Dense>
#include <ceres/ceres.h>
#include <complex>
#include <vector>

#include "loopsmith/ident/fit.hpp"
#include "loopsmith/model/plant_fit.hpp"
#include "loopsmith/model/signals.hpp"

namespace loopsmith::ident::fit_support {

/// theta's length: the numerator's zeros + 1 coefficients, then D's poles (D's constant is 1).
int parameter_count(const ModelStructure& m);
/// Throws UsageError for a structure out of the documented range or not strictly proper.
void check_structure(const ModelStructure& m);
bool finite_all(const std::vector<double>& v);
/// theta finite, with D's leading coefficient and N's nonzero (the model keeps its structure).
bool usable(const ModelStructure& m, const std::vector<double>& theta);
/// The log-complex error of a model's response at f's points: w ln|Hm/H| and w arg(Hm/H) for
/// each, into residuals[2 i], [2 i + 1]; false where Hm / H is 0 or not finite.
bool log_complex_residuals(const model::FrequencyResponse& f, const std::vector<std::complex<double>>& model,
                           const std::vector<double>& weight, double* residuals);
/// Weight of a response's point i: 1 / the scatter of ln H, or sqrt(g / (1 - g)) from the
/// coherence alone.
double point_weight(const model::FrequencyResponse& f, std::size_t i);
/// The frequency points that carry a response (ident::motionless_points left out).
model::FrequencyResponse informative(const model::FrequencyResponse& f);
/// tf, K, wn and zeta from theta.
void fill_derived(model::PlantFit& f, const ModelStructure& m);
/// Delta-method standard deviations of K, wn, zeta from the covariance of theta (its top-left p x p).
void derived_stddev(model::PlantFit& f, const ModelStructure& m, const Eigen::MatrixXd& cov);
/// cov = s^2 (J^T J)^-1 from the problem's Jacobian at its current point; rows: the data residuals.
Eigen::MatrixXd covariance(ceres::Problem& problem, int params, int rows, double* sigma2_out);
/// A time-domain fit's parameters q = [theta, bias, y0, ...] and their covariance into fit:
/// theta, its deviations and covariance, the bias, y0 (the first log's) and the derived figures.
void take_time_domain_parameters(model::PlantFit& fit, const ModelStructure& m, const std::vector<double>& q,
                                 const Eigen::MatrixXd& cov);
/// 100 (1 - sqrt(sse / |y - mean y|^2)) over the logs (each about its own mean); NaN for flat logs.
double nrmse_fit_percent(const std::vector<const model::Signals*>& logs, double sse);
/// The residuals' sum of squares with each log's own mean taken out (its rows of e, in order),
/// each log's y0 (y0[l]) moved by `sign` times that mean: the best y0s for those residuals.
double centre_logs(const std::vector<const model::Signals*>& logs, const std::vector<double>& e, double* y0, double sign);
/// The residuals' integrated autocorrelation tau = 1 + 2 sum rho_k, each log's (its rows of r,
/// in order; the sum cut where rho first turns negative), the largest over the logs: the samples
/// per independent one, by which s^2 (J^T J)^-1 is scaled where the residuals are not white.
double correlation_time(const std::vector<const model::Signals*>& logs, const std::vector<double>& r);
/// Levenberg-Marquardt, dense QR, silent.
ceres::Solver::Options solver_options(int max_iterations);
/// converged and message: Ceres' verdict, finite parameters, stable poles besides the integrators.
void judge(model::PlantFit& f, const ModelStructure& m, const ceres::Solver::Summary& s);

}  // namespace loopsmith::ident::fit_support
