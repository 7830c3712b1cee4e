// Quantitative Feedback Theory bounds on the Nichols chart (Horowitz), for a plant set seen as
// one nominal plant P0 and its templates {P_i(jw)} at design frequencies w.
//
// A bound at w is the set of nominal loop values L0 = Gc P0 (jw) for which every plant of the
// template meets a closed-loop specification; with L_i = L0 P_i / P0 = m e^{j psi},
//   robust stability |L_i / (1 + L_i)| <= mu   <=> (1 - mu^2) m^2 - 2 mu^2 cos(psi) m - mu^2 <= 0
//   sensitivity      |1 / (1 + L_i)|   <= delta <=> delta^2 m^2 + 2 delta^2 cos(psi) m + delta^2 - 1 >= 0
//   control effort   |Gc / (1 + L_i)| theta_max <= u_max, with |Gc| = |L0| / |P0|:
//                    (1/|P_i|^2 - U^2) m^2 - 2 U^2 cos(psi) m - U^2 <= 0,   U = u_max / theta_max
// each a quadratic in m, solved exactly for every phase of a grid. The check itself does not
// need the bounds: at each design frequency the compensator either meets every specification
// on every plant or it does not, and that is what fails a script; the bounds show the
// designer where the nominal loop must pass.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "loopsmith/units.hpp"
#include "loopsmith/model/plant.hpp"
#include "loopsmith/lti/transfer_function.hpp"

namespace loopsmith::analysis {

enum class QftSpec { kRobustStability, kSensitivity, kControlEffort };
const char* to_string(QftSpec s);

struct QftOptions {
  std::vector<double> w_design_rad_s{0.1, 0.3, 1.0, 3.0, 10.0, 30.0};  ///< Unit: [rad/s]
  std::optional<double> mu_db;     ///< robust stability bound on |L/(1+L)|. Unit: [dB]
  std::optional<double> delta_db;  ///< sensitivity bound on |1/(1+L)|. Unit: [dB]
  bool control_effort = false;     ///< the drive bound, with theta_max and limit below
  double theta_max_rad = 5.0 * kRadPerDeg;  ///< Unit: [rad]
  double limit_counts = 1000.0;                        ///< Unit: [counts]
  std::size_t nominal = 0;         ///< index of the nominal plant in the set
  int phase_points = 361;          ///< phase grid over [-360, 0] deg
  bool nominal_curve = false;      ///< also the nominal loop's Nichols curve (for a chart)
  /// Delay the loop adds to every plant's delay_s: a compensator's delay_s. Unit: [s]
  double loop_delay_s = 0.0;
  /// Throws UsageError naming the field that breaks a rule (for a set of `plants` plants).
  void validate(std::size_t plants) const;
};

/// One specification at one design frequency.
struct QftBound {
  double w_rad_s = 0.0;
  QftSpec spec = QftSpec::kRobustStability;
  std::vector<double> phase_deg;  ///< the phase grid of the nominal loop. Unit: [deg]
  /// per phase, the nominal loop gains [dB] that violate the spec, as closed intervals
  /// (an unbounded end is +-inf)
  std::vector<std::vector<std::pair<double, double>>> forbidden_db;
};

struct QftTemplatePoint {
  std::string plant;
  double phase_deg = 0.0;  ///< arg P_i(jw) - arg P0(jw) + arg L0(jw). Unit: [deg]
  double gain_db = 0.0;    ///< |L_i(jw)| in dB. Unit: [dB]
};

struct QftCheck {
  double w_rad_s = 0.0;
  QftSpec spec = QftSpec::kRobustStability;
  std::string plant;       ///< the plant where the spec is closest to failing (or fails)
  double value_db = 0.0;   ///< that plant's closed-loop value (|T|, |S| or effort). Unit: [dB]
  double bound_db = 0.0;   ///< the spec. Unit: [dB]
  bool pass = false;
};

/// Templates from the identification's uncertainty (analysis/uncertainty.hpp, qft_cloud): each
/// uncertain plant's region of probability P as plants. The check is made on every plant of the
/// region; the templates and bounds on those on the convex hull of its points at each frequency.
struct QftCloud {
  double confidence = 0.0;
  std::vector<model::Plant> region;              ///< every uncertain plant's region, as plants
  std::vector<std::vector<std::size_t>> hull;    ///< per design frequency: indices into region
};

struct QftResult {
  QftOptions options;
  double cloud_confidence = 0.0;    ///< with a QftCloud: its P; 0 for the set's plants alone
  std::size_t cloud_region = 0;     ///< with a QftCloud: the region's plants
  std::vector<std::size_t> cloud_hull;  ///< with a QftCloud: per design frequency, the hull's plants
  std::string nominal;
  std::vector<QftBound> bounds;
  std::vector<std::vector<QftTemplatePoint>> templates;  ///< per design frequency, every plant's L_i
  std::vector<std::pair<double, double>> nominal_points;  ///< L0 at each design w: (phase deg, gain dB)
  std::vector<QftCheck> checks;
  std::vector<std::pair<double, double>> nominal_curve;  ///< with nominal_curve: (phase deg, gain dB)
  bool all_pass() const;
};

/// cloud (optional): templates from the identification's uncertainty besides the plants'.
QftResult analyze_qft(const std::vector<model::Plant>& plants, const lti::TransferFunction& compensator,
                      const QftOptions& options, const QftCloud* cloud = nullptr);

/// One line per failed check ("sensitivity at 10 rad/s on plant 1: 0.88 dB > 0.50 dB").
std::vector<std::string> check_qft(const QftResult& q);

}  // namespace loopsmith::analysis
