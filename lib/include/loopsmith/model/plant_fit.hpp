// A fitted plant model and the statistics of its fit (ident/fit.hpp computes them): what a
// fitted plant set carries beside `num` and `den`, so that a later stage can tell how well the
// plant is known.
#pragma once

#include <complex>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "loopsmith/lti/transfer_function.hpp"
#include "loopsmith/model/plant.hpp"
#include "loopsmith/model/signals.hpp"

namespace loopsmith::model {

/// A hydraulic joint fitted to logs (ident/hydraulic_fit.hpp), its torques and pressures over the
/// inertia (a log tells J from none of them): the linearization's K, wn and zeta, the leakage's
/// share of its damping, the valve's pressure drop and the friction.
struct HydraulicEstimate {
  double velocity_gain = 0.0;  ///< K of the linearization. Unit: [rad/s/counts]
  double wn_rad_s = 0.0;       ///< Unit: [rad/s]
  double zeta = 0.0;
  double leakage_share = 0.5;  ///< lambda / (lambda + beta): the valve's leakage, the rest viscous
  /// D P_s / J: the torque capacity over the inertia; inf: a valve without pressure drop. Unit: [rad/s^2]
  double supply_acceleration = 0.0;
  double coulomb_acceleration = 0.0;   ///< tau_c / J. Unit: [rad/s^2]
  double stiction_acceleration = 0.0;  ///< tau_s / J >= tau_c / J. Unit: [rad/s^2]
  double leakage_share_stddev = 0.0, supply_acceleration_stddev = 0.0;
  double coulomb_acceleration_stddev = 0.0, stiction_acceleration_stddev = 0.0;
};

/// A friction fit's standard deviations by parametric bootstrap (PlantFitJob::friction_bootstrap):
/// the fit refitted on logs the rig would record of the fitted joint.
struct FitBootstrap {
  int replicates = 0;          ///< refits that the spread is taken over
  double noise_rad = 0.0;      ///< the replicates' position noise: the residuals' less the quantizer's share. Unit: [rad]
  double count_rad = 0.0;      ///< their resolver's count, the log's (0: none). Unit: [rad]
  std::uint64_t seed = 0;      ///< the first replicate's noise seed (the others follow it)
  /// The replicates' mean off the fit, relative: what the fit does to such logs on average (its
  /// bias there), for d, r, K, wn, zeta.
  double coulomb_deflection_offset = 0.0, stiction_ratio_offset = 0.0;
  double velocity_gain_offset = 0.0, wn_offset = 0.0, zeta_offset = 0.0;
  /// The curvature's standard deviations of d and r (s^2 (J^T J)^-1 scaled by the residuals'
  /// correlation time), which the bootstrap's replace. Unit: [rad], [1]
  double coulomb_deflection_curvature_stddev = 0.0, stiction_ratio_curvature_stddev = 0.0;
};

struct PlantFit {
  bool converged = false;          ///< the last stage converged to a stable model
  std::string message;             ///< why not, or how it ended
  std::string domain;              ///< "frequency" or "time"
  lti::TransferFunction tf;        ///< position over command. Unit: [rad/counts]
  std::vector<double> theta;       ///< [b_0..b_m, a_n..a_1]
  std::vector<std::string> names;  ///< b0.., a<n>..a1
  std::vector<double> theta_stddev;
  std::vector<double> theta_covariance;  ///< of theta, row-major (theta.size() squared); empty when not computed
  double velocity_gain = 0.0, velocity_gain_stddev = 0.0;  ///< b_m. Unit: [rad/s/counts] for I = 1
  double wn_rad_s = 0.0, wn_stddev = 0.0;  ///< the lowest complex pair's natural frequency, NaN if none
  double zeta = 0.0, zeta_stddev = 0.0;    ///< its damping ratio, NaN if none
  double bias_counts = 0.0, bias_stddev = 0.0;          ///< time domain. Unit: [counts]
  double y0_rad = 0.0, y0_stddev = 0.0;                 ///< time domain. Unit: [rad]
  double deadzone_counts = 0.0, deadzone_stddev = 0.0;  ///< time domain with deadzone. Unit: [counts]
  double mag_error_db = 0.0;       ///< RMS of 20 log10 |Hm/H| over the FRF points, weighted as the fit
  double phase_error_deg = 0.0;    ///< RMS of arg(Hm/H), weighted as the fit. Unit: [deg]
  double nrmse_fit_percent = 0.0;  ///< time domain: 100 (1 - |y - y_m| / |y - mean y|); NaN otherwise
  /// Time domain with friction (FitOptions::friction): the stick-slip element fitted with the
  /// plant, its Coulomb deflection and stiction ratio with their standard deviations.
  std::optional<PlantFriction> friction;
  /// Time domain with friction, when the log shows none (the stick-slip model fits it no better
  /// than the linear one beyond chance): why `friction` is empty.
  std::string friction_note;
  /// With friction and PlantFitJob::friction_bootstrap: where the standard deviations came from.
  std::optional<FitBootstrap> bootstrap;
  /// Time domain with the hydraulic joint (fit-plant --hydraulic): the joint the plant linearizes.
  std::optional<HydraulicEstimate> hydraulic;
  int iterations = 0;              ///< LM iterations of the last stage
  int points = 0;                  ///< FRF points or log samples of the last stage
};

/// Standard deviations of the `num` and `den` arrays, descending (0 for the fixed coefficients).
std::pair<std::vector<double>, std::vector<double>> coefficient_stddev(const PlantFit& f);
/// The model's poles by increasing modulus (upper half-plane first), round-off below 1e-12 cleared.
std::vector<std::complex<double>> sorted_poles(const PlantFit& f);

/// One fitted plant with the data it was fitted to.
struct FittedPlant {
  std::string name;               ///< plant name (the input's file stem by default)
  std::string source;             ///< input file
  FrequencyResponse frf;          ///< the data the model is compared with
  PlantFit fit;
  double sample_rate_hz = 0.0;    ///< rate the model was fitted at (0: continuous). Unit: [Hz]
  double clipped_fraction = 0.0;  ///< of the log's command at the DAC limit
};

}  // namespace loopsmith::model
