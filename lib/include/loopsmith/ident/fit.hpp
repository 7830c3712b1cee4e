// Plant model fitting (`fit-plant`): the "group of linear models" of [HDTS], section 3.
//
// Structure: P(s) = N(s) / (s^I D(s)), N(s) = b_0 s^m + ... + b_m, D(s) = a_n s^n + ... +
// a_1 s + 1; the paper's K / (a s^3 + b s^2 + s) is m = 0, n = 2, I = 1 (theta = [K, a, b]).
// b_m is the gain of s^I P at s = 0: the velocity gain K for I = 1.
//
// 1. Start (linear): Levy's equation error N - H s^I D = 0 at the measured points, weighted to
//    relative error (1/|H|), then Sanathanan-Koerner iterations that divide by the previous
//    s^I D, which turn the equation error into the output error N/(s^I D) - H. Data from a
//    sampled rig are first advanced by the ZOH's half sample, e^{jwT/2}, its first-order effect.
// 2. Frequency domain (Ceres, Levenberg-Marquardt): the log-complex error
//        ln(Hm(w_i) / H_i) = ln|Hm/H_i| + j arg(Hm/H_i),
//    each weighted by sqrt(g/(1-g)), g the coherence (the inverse standard deviation of ln H for
//    an H1 estimate), Hm the exact ZOH discretization at the data's rate, e^{jwT} -> C (zI -
//    Phi)^-1 Gamma: no half-sample approximation, so a sampled log does not bias the model.
// 3. Time domain (from a log): output error of the ZOH-discretized model driven by the logged
//    command, y_m[k] = y0 + C x[k], x[k+1] = Phi x[k] + Gamma dz(u[k] + bias), with the valve
//    bias, the initial position y0 (and a deadzone) as extra parameters. The Jacobian comes from
//    the sensitivity recursion dx/dtheta (one pass over the log), with dPhi, dGamma, dC by
//    central differences of the matrix exponential.
// Standard deviations: cov = s^2 (J^T J)^-1 at the optimum, s^2 the residual variance; K, wn
// and zeta by the delta method.
#pragma once

#include <complex>
#include <string>
#include <vector>

#include "loopsmith/runtime/hardware.hpp"
#include "loopsmith/io/frf_csv.hpp"
#include "loopsmith/model/log_table.hpp"
#include "loopsmith/model/plant_fit.hpp"
#include "loopsmith/model/signals.hpp"
#include "loopsmith/lti/transfer_function.hpp"

namespace loopsmith::ident {

struct ModelStructure {
  int zeros = 0;        ///< numerator degree m
  int poles = 2;        ///< degree n of D (poles besides the integrators)
  int integrators = 1;  ///< I
};

struct FitOptions {
  ModelStructure structure;
  double sample_rate_hz = 0.0;  ///< rate of the data; > 0 fits the ZOH-sampled model. Unit: [Hz]
  int sk_iterations = 30;       ///< Sanathanan-Koerner iterations
  int max_iterations = 200;     ///< Levenberg-Marquardt iterations, each stage
  bool deadzone = false;        ///< time domain: also estimate an input deadzone
  /// Time domain: also estimate stick-slip friction (fit_time_domain_friction); not with a deadzone.
  bool friction = false;
  /// Time domain: fit a hydraulic joint (fit_hydraulic_joint: the square-root valve, the oil, torque
  /// friction) and write its linearization; not with a deadzone or `friction`.
  bool hydraulic = false;
};


/// The model of a parameter vector.
lti::TransferFunction model_of(const ModelStructure& m, const std::vector<double>& theta);

/// Levy + Sanathanan-Koerner, then Ceres on the log-complex error. Throws UsageError on a
/// structure with fewer points than parameters.
model::PlantFit fit_frequency_response(const model::FrequencyResponse& f, const FitOptions& o);

/// Output-error refinement on a log, from a start (a frequency-domain fit).
model::PlantFit fit_time_domain(const model::Signals& s, const model::PlantFit& start, const FitOptions& o);

/// Output error with stick-slip friction in the model (`fit-plant --friction`): the time-domain
/// model above with the element of model::make_stick_slip (Coulomb deflection d, stiction ratio
/// r) between the plant's output, the actuator, and the joint the log reads,
///   y_m[k] = y0 + el(C x)[k],
/// the element following the actuator's continuous path between samples (kFrictionFitSubsteps
/// exact substeps a sample, a cubic Hermite on each, cut at its turning points), starting at
/// rest, centred in its play. Parameters: theta, the bias, one y0 a log, ln d and ln b, b =
/// (1 + r) d the travel from a reversal to the breakaway; the friction shared by every log
/// (several logs of one joint, at several levels, fitted together). The cost is rough in the
/// friction (lib/src/ident/friction_fit.cpp says why), so:
/// 1. the describing-function fit of the logs' stepped sines: H = P N(|P| U) at each step (exact
///    for the fundamental in open loop), from a (d, r) grid's corrected plants P = H / N: d and
///    the plant (r it barely sets); without stepped sines the linear fit `start` stands;
/// 2. the bias and y0 on that plant, then a scan of (d, r) with the plant held;
/// 3. Levenberg-Marquardt on a smooth model (each breakaway's jump spread over one sample, the
///    Jacobian analytic), the plant first, then everything;
/// 4. the rig's sampled model: Levenberg-Marquardt with b held and a scan of b.
/// Standard deviations as above, d and r by the delta method, each inflated by the residuals'
/// correlation. Throws UsageError without a log, with logs of other rates, with a deadzone.
model::PlantFit fit_time_domain_friction(const std::vector<const model::Signals*>& logs, const model::PlantFit& start,
                                         const FitOptions& o);

/// Substeps a sample of the friction fit's actuator path.
inline constexpr int kFrictionFitSubsteps = 4;

/// Model response at the points of f: the ZOH-sampled model when sample_rate_hz > 0.
std::vector<std::complex<double>> model_response(const lti::TransferFunction& g, const std::vector<double>& w_rad_s,
                                                 double sample_rate_hz);

/// Fills mag_error_db and phase_error_deg of fit against f.
void score(model::PlantFit& fit, const model::FrequencyResponse& f, double sample_rate_hz);

/// What fit-plant does with one input: a frequency response (an FRF table) fitted as it is, or a
/// log analyzed into one (stepped sine or Welch, `method` "auto" telling them apart) and fitted,
/// then refined in the time domain unless frequency_only.
struct PlantFitJob {
  FitOptions fit;
  model::LogColumns columns;
  std::string method = "auto";     ///< log analysis: auto, stepped or welch
  bool frequency_only = false;     ///< from a log, stop after the frequency-domain fit
  bool continuous = false;         ///< fit the continuous model, ignoring the sampling
  double sample_rate_hz = 0.0;     ///< a frequency response's data rate; 0: its file's. Unit: [Hz]
  double dac_limit_counts = runtime::kDacMaxCounts;  ///< |u| at this is clipped (reported). Unit: [counts]
  /// An analyser's response by named columns (every input is then read as one); it has no
  /// sample rate of its own: `sample_rate_hz` or `continuous` must say how it was measured.
  io::FrfColumns frf_columns;
  /// With FitOptions::friction, > 0: the standard deviations by parametric bootstrap, this many
  /// refits of logs the rig would record of the fitted joint (ident::simulate_rig under each
  /// log's command, with the fit's bias and friction, the residuals' noise less the quantizer's
  /// share, read in the log's counts), their spread replacing the curvature's; 8 to 1000. The
  /// sampled model's cost is rough in the friction (its events move by whole samples): the
  /// estimate's scatter from one log to the next is several times what the curvature at its
  /// minimum says (tests/ident/friction_fit_test.cpp measures both). Open-loop logs.
  int friction_bootstrap = 0;
  std::uint64_t bootstrap_seed = 1;  ///< the first replicate's noise seed
  /// Throws UsageError naming the field that breaks a rule.
  void validate() const;
};

/// text: the file's content (for an FRF's comment lines); table: it parsed as a log CSV.
model::FittedPlant fit_plant(const model::LogTable& table, const std::string& text, const std::string& name,
                             const PlantFitJob& job);
/// Logs (not frequency responses) of one joint, one plant: the linear fits on the first, the
/// friction model (FitOptions::friction) or the hydraulic joint (FitOptions::hydraulic), one of
/// which more than one log needs, on all of them. The plant's frf is the first log's.
model::FittedPlant fit_plant_logs(const std::vector<const model::LogTable*>& tables, const std::string& name,
                                  const PlantFitJob& job);

}  // namespace loopsmith::ident
