// Limit cycles predicted by the describing function ([HDTS] section 4, step 1; Fig. 8):
// the solutions (A, w) of
//   1 + N(A) L(jw) = 0
// for a loop L (compensator times plant, continuous, or sampled in the w-plane) and an element N.
// Found from a scan of both curves on the Nichols plane (L(jw) over w, -1/N(A) over A), every
// crossing refined by Newton's method in (ln A, ln w) to a residual under 1e-12, and judged by
// the Loeb criterion: writing 1 + N L = U + jV, the cycle is stable when
//   dU/dA dV/dw - dU/dw dV/dA > 0.
// (The sign is the one under which a relay around K/(s(s+1)(s+2)) has its classic stable cycle.)
#pragma once

#include <complex>
#include <memory>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "loopsmith/model/compensator.hpp"
#include "loopsmith/model/discrete_compensator.hpp"
#include "loopsmith/model/nonlinearity.hpp"
#include "loopsmith/model/plant.hpp"
#include "loopsmith/lti/polynomial.hpp"
#include "loopsmith/lti/transfer_function.hpp"
#include "loopsmith/lti/zpk.hpp"

namespace loopsmith::analysis {

/// A loop evaluated on the frequency axis, from its factored form: continuous, or sampled (the
/// scaled w-plane, w below Nyquist).
struct LoopFunction {
  explicit LoopFunction(lti::Zpk l) : zpk(std::move(l)), axis(zpk) {}
  lti::Zpk zpk;
  lti::AxisLoop axis;
  std::complex<double> at(double w) const;
  /// dL/dw
  std::complex<double> d_dw(double w) const;
  /// The highest frequency on the axis: infinity, or Nyquist when sampled.
  double w_end() const { return zpk.w_end(); }
};

/// Gc P, continuous; or sampled at T (Tustin compensator, ZOH plant) when T > 0.
/// delay_s: the plant's input delay (continuous e^{-s delay}; sampled, by lti::sampled_plant).
LoopFunction make_loop(const lti::TransferFunction& compensator, const lti::TransferFunction& plant, double sample_time_s,
                       double delay_s = 0.0);

/// exact_cycle with measurement noise (CycleSimOptions::noise_rad): noise has no periodic orbit,
/// so this is what the loop as the rig runs it (the seeded noise, the resolver, the DAC) does
/// started on the noiseless orbit, settled and measured as simulate_cycle measures.
struct OrbitUnderNoise {
  double noise_rad = 0.0;  ///< the noise's standard deviation. Unit: [rad]
  std::uint64_t seed = 0;
  /// The loop keeps the orbit: it still oscillates after settling, its mean period's amplitude
  /// and its frequency within kNoiseKeepsOrbit of the orbit's.
  bool keeps = false;
  double amplitude_rad = 0.0;        ///< the mean period's half peak-to-peak of the element input. Unit: [rad]
  double joint_amplitude_rad = 0.0;  ///< ... of the element output (the joint). Unit: [rad]
  double w_rad_s = 0.0;              ///< 2 pi / the mean period (0: no oscillation). Unit: [rad/s]
  double band_low_rad = 0.0, band_high_rad = 0.0;  ///< the least and the greatest period's amplitude. Unit: [rad]
  std::string note;                  ///< what it does, in words
};
/// How close to the orbit a loop with noise must stay to keep it: the hunting check's 10 %.
inline constexpr double kNoiseKeepsOrbit = 0.10;

struct ExactCycle {
  bool found = false;
  double amplitude_rad = 0.0;        ///< half the peak-to-peak of the element input. Unit: [rad]
  double joint_amplitude_rad = 0.0;  ///< ... of the element output (the joint). Unit: [rad]
  double w_rad_s = 0.0;              ///< 2 pi / period. Unit: [rad/s]
  /// The loop keeps this cycle: for the exact orbit, runs started 2 % off it settle back within
  /// 1 % (max_multiplier under 1, or a band around an orbit unstable on its pattern of events).
  bool stable = false;
  double max_multiplier = 0.0;       ///< the largest |Floquet multiplier|, on the orbit's pattern of events
  /// Where the loop settles: the least and the greatest period's amplitude of the element input
  /// (0 when it does not settle). Unit: [rad]
  double band_low_rad = 0.0, band_high_rad = 0.0;
  bool quasi_periodic = false;       ///< what it settles into never repeats after a whole number of samples
  /// simulate_cycle: what the loop reads of the joint (through the resolver, with the noise),
  /// measured as analysis::measure_hunting measures a log: the mean half peak-to-peak a period,
  /// and 2 pi / the mean period (0 when the reading does not oscillate). Units: [rad], [rad/s]
  double read_amplitude_rad = 0.0, read_w_rad_s = 0.0;
  int period_samples = 0;
  std::string note;                  ///< why not found, when so
  std::optional<OrbitUnderNoise> under_noise;  ///< exact_cycle's found orbit, with the options' noise
};

struct LimitCycle {
  double amplitude_rad = 0.0;        ///< A at the element input. Unit: [rad]
  double joint_amplitude_rad = 0.0;  ///< the output's amplitude (the joint). Unit: [rad]
  double w_rad_s = 0.0;              ///< Unit: [rad/s]
  bool stable = false;               ///< Loeb
  double residual = 0.0;             ///< |1 + N(A) L(jw)| at the solution
  double loeb = 0.0;                 ///< the Loeb expression (stable when > 0)
  std::optional<ExactCycle> exact;      ///< the true periodic orbit (--exact)
  std::optional<ExactCycle> simulated;  ///< the settled oscillation of a time simulation (--simulate)
};

struct LimitCycleOptions {
  double w_min_rad_s = 1e-3;
  double w_max_rad_s = 1e3;  ///< clipped below Nyquist when sampled
  int w_points = 1200;
  int a_points = 300;
  double a_span = 1e4;  ///< A from the element's threshold to this many times it
};

struct LimitCycleResult {
  std::vector<LimitCycle> cycles;  ///< by increasing amplitude
  /// Without a crossing: the closest the curves come, in dB at equal phase, and where.
  double closest_approach_db = 0.0;
  double closest_w_rad_s = 0.0;
  double closest_amplitude_rad = 0.0;
};

LimitCycleResult find_limit_cycles(const model::Nonlinearity& element, const LoopFunction& loop, const LimitCycleOptions& options);

/// The describing-function cycle 1 + N(A) L(jw) = 0 by Newton in (ln A, ln w) from (A, w), as
/// find_limit_cycles refines its seeds; nothing when it does not converge (residual under 1e-12).
std::optional<LimitCycle> refine_limit_cycle(const model::Nonlinearity& element, const LoopFunction& loop, double A, double w);

/// One plant and element of a limit-cycle analysis, with where its cycles sit on the Nichols chart.
struct LimitCycleCase {
  std::string plant;
  std::size_t plant_index = 0;  ///< into the analysis' plants
  std::shared_ptr<const model::Nonlinearity> nonlinearity;  ///< the element (`element` is its name)
  double ratio = 0.0;  ///< stiction / Coulomb (0 when another element is used)
  std::string element;
  /// The element's output is the joint's position (Nonlinearity::output_is_joint): only then are
  /// the cycles' joint amplitudes reported.
  bool joint_output = true;
  analysis::LimitCycleResult result;
  /// The loop with the element taken as a unit gain is stable under unity feedback. When not,
  /// no cycle analysis holds: the report says so and every check fails.
  bool linear_stable = true;
  /// Where each cycle sits on the Nichols chart (the loop's phase branch): (phase deg, gain dB).
  std::vector<std::pair<double, double>> markers;
};

/// A curve on the Nichols plane.
struct NicholsCurve {
  std::string name;
  std::vector<double> phase_deg, gain_db;
};

/// The critical locus -1/N(A) on the Nichols plane for A over [a_from, a_from * span] (points
/// log spaced; amplitudes with N = 0 skipped), phase unwrapped along A; each point's A in
/// `amplitudes` when asked. A chart starts it in (-360, 0] deg.
NicholsCurve critical_locus(const model::Nonlinearity& element, double a_from, double span, int points,
                            std::vector<double>* amplitudes = nullptr);

/// One element of an analysis: a member of the stick-slip family (its ratio), or another element.
struct ElementCase {
  std::shared_ptr<const model::Nonlinearity> element;
  double ratio = 0.0;  ///< stiction / Coulomb for a stick-slip family member; 0 for another element
};

/// The paper's family of Fig. 8: stick-slip with compliance at Coulomb deflection d, one ratio each.
std::vector<ElementCase> stick_slip_family(double coulomb_deflection_rad, const std::vector<double>& ratios);

struct LimitCycleAnalysisOptions {
  double sample_rate_hz = 0.0;  ///< 0: the continuous loop; else as it runs (Tustin, ZOH). Unit: [Hz]
  bool exact = false;           ///< also the true periodic orbit (needs a sample rate)
  bool simulate = false;        ///< also the settled oscillation of a time simulation (needs a sample rate)
  bool curves = false;          ///< the loops' and the critical loci's curves, for a chart
  LimitCycleOptions search;
  /// The sections the loop runs (a gain file's [joint.discrete]): the describing-function loop,
  /// the exact orbit and the simulation all use them, at their own rate, which sample_rate_hz
  /// must equal. Without them, the compensator by Tustin.
  std::optional<model::DiscreteCompensator> discrete;
  /// Delay the loop adds to every plant's delay_s (model::loop_plant): a compensator's delay_s,
  /// a gain file's compute_delay_samples periods; the simulations run it too. Unit: [s]
  double loop_delay_s = 0.0;
  /// The simulation's measurement of the joint (CycleSimOptions): seeded noise (the simulated
  /// loop's, and about the exact orbit: ExactCycle::under_noise) and a resolver of this many
  /// bits (0: none). Units: [rad], [bits]
  double noise_rad = 0.0;
  int resolver_bits = 0;
  std::uint64_t seed = 1;
  double reference_rad = 0.0;  ///< the position the simulated loop holds (CycleSimOptions). Unit: [rad]
  /// The servo's anti-windup and command limit (CycleSimOptions::servo), which the exact and
  /// simulated cycles run; the describing function's loop is the linear one.
  std::optional<model::ServoRules> servo;
  /// Throws UsageError naming the field that breaks a rule.
  void validate() const;
};

struct LimitCycleAnalysis {
  std::vector<LimitCycleCase> cases;  ///< every plant with every element
  std::vector<NicholsCurve> loops;    ///< with curves: each plant's loop
  std::vector<NicholsCurve> critical; ///< with curves: each element's -1/N(A)
};

/// Fig. 8 for a plant set: every plant's loop Gc P against every element.
LimitCycleAnalysis analyze_limit_cycles(const std::vector<model::Plant>& plants, const model::Compensator& compensator,
                                        const std::vector<ElementCase>& elements, const LimitCycleAnalysisOptions& options);
/// The same with each plant's own elements (elements_per_plant[i] for plants[i]: a plant set's
/// [plant.friction], say).
LimitCycleAnalysis analyze_limit_cycles(const std::vector<model::Plant>& plants, const model::Compensator& compensator,
                                        const std::vector<std::vector<ElementCase>>& elements_per_plant,
                                        const LimitCycleAnalysisOptions& options);

/// One line per stable cycle whose amplitude at the element input exceeds max_amplitude_rad
/// ("plant 1, ratio 5: stable cycle of 0.003045 rad > 0.003 rad"). Empty: all pass.
std::vector<std::string> check_limit_cycles(const LimitCycleAnalysis& a, double max_amplitude_rad);

}  // namespace loopsmith::analysis
