// Compensator synthesis for a whole plant set, in the paper's structure
//   Gc(s) = gain prod_i (s/z_i + 1) / prod_j (s/p_j + 1) + ki / s
// ([HDTS] Eq. 1: one lead zero, two lag poles, a small integral gain), against the paper's
// specs on every plant: DC gain >= the stiffness requirement (10,000 counts/rad), gain margin
// >= 20 dB, phase margin >= a minimum, the drive bound of Eq. 2, closed-loop stability. The
// loop is judged as it runs when a sample rate is given (Tustin compensator, ZOH plant).
//
// Search: NLopt's ISRES (global, stochastic ranking of the constraints; seeded, so runs
// repeat) over log-scaled parameters, then COBYLA (local, derivative-free) from the best of
// ISRES and from the baseline design if one is given; the best feasible point wins. Objectives:
// the widest worst-case gain crossover (fastest slowest plant), the smallest worst-case
// peak sensitivity, or the smallest predicted friction limit cycle (the describing-function
// prediction of analysis/limit_cycle.hpp for stick-slip at the specs' deflection and ratio, the
// largest stable cycle over the plants; the paper's goal in shaping Eq. 1, section 4 step 1).
#pragma once

#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "loopsmith/units.hpp"
#include "loopsmith/model/compensator.hpp"
#include "loopsmith/model/discrete_compensator.hpp"
#include "loopsmith/model/gains.hpp"
#include "loopsmith/model/plant.hpp"

namespace loopsmith::design {

struct DesignSpecs {
  double stiffness_counts_per_rad = 10000.0;  ///< DC gain of the lead-lag part at least this
  double gm_min_db = 20.0;                    ///< on every plant. Unit: [dB]
  double pm_min_deg = 60.0;                   ///< on every plant. Unit: [deg]
  double theta_max_rad = 5.0 * kRadPerDeg;  ///< drive bound's reference step. Unit: [rad]
  double drive_limit_counts = 1000.0;         ///< drive bound. Unit: [counts]
  double sample_rate_hz = 0.0;                ///< judge the sampled loop; 0: continuous. Unit: [Hz]
  /// The command computed from sample k is applied at k + this (0 or 1), with sample_rate_hz.
  int compute_delay_samples = 0;
  /// The friction the limit-cycle objective predicts cycles for (stick-slip with compliance).
  double coulomb_deflection_rad = 0.001;  ///< Unit: [rad]
  double stiction_ratio = 10.0;           ///< the paper's largest ratio: the worst case
  /// Throws UsageError naming the field (DesignSpecs::...) that breaks a rule.
  void validate() const;
};

enum class Objective { kCrossover, kPeakSensitivity, kLimitCycle };
const char* to_string(Objective o);
Objective objective_from_string(const std::string& s);

/// A design judged on the plant set.
struct Evaluation {
  std::vector<model::PlantFigures> plants;
  double worst_gm_db = 0.0, worst_pm_deg = 0.0, worst_ms_db = 0.0, min_crossover_rad_s = 0.0, max_drive_counts = 0.0;
  std::size_t worst_gm_plant = 0, worst_pm_plant = 0, worst_ms_plant = 0, min_crossover_plant = 0, max_drive_plant = 0;
  bool all_stable = false;
  bool dc_gain_ok = false;
  bool feasible = false;   ///< every spec met on every plant
  std::string binding;     ///< the spec that binds most (violated most, or closest to it)
  double objective = 0.0;  ///< value of the chosen objective (crossover: rad/s; Ms: dB; limit cycle: rad)
  /// The largest stable friction limit cycle predicted on any plant (amplitude at the element
  /// input), with the limit-cycle objective; 0 when no plant has one. Unit: [rad]
  double max_limit_cycle_rad = std::numeric_limits<double>::quiet_NaN();  // NaN: not asked for
  std::size_t max_limit_cycle_plant = 0;
};

/// Judges a compensator (continuous; sampled by Tustin when specs.sample_rate_hz > 0).
Evaluation evaluate(const model::Compensator& c, const std::vector<model::Plant>& plants, const DesignSpecs& specs,
                    Objective objective);

/// The same for a loop run by an already discretized compensator (what a gain file holds).
Evaluation evaluate(const model::DiscreteCompensator& d, double dc_gain, const std::vector<model::Plant>& plants,
                    const DesignSpecs& specs, Objective objective);

struct SynthesisOptions {
  int zeros = 1;                ///< lead zeros
  int poles = 2;                ///< lag poles (>= zeros)
  bool integral = true;         ///< the parallel ki/s path
  Objective objective = Objective::kCrossover;
  unsigned seed = 1;
  int global_evaluations = 6000;
  int local_evaluations = 1500;
  double corner_min_rad_s = 0.003;
  double corner_max_rad_s = 300.0;
  double gain_max_factor = 30.0;  ///< gain at most this times the stiffness requirement
  double ki_min = 0.1, ki_max = 3000.0;
  /// Called now and then with (evaluations so far, best objective so far, feasible found).
  std::function<void(int, double, bool)> progress;
  /// Throws UsageError naming the field (SynthesisOptions::...) that breaks a rule.
  void validate() const;
};

struct SynthesisResult {
  bool feasible = false;
  model::Compensator design;  ///< the best design found (feasible, or the least infeasible)
  Evaluation evaluation;
  int evaluations = 0;
  /// Each parameter that ended on a bound of the search box (within 0.1 % of it), said with the
  /// option that sets the bound: the optimum may lie beyond it ("zero 1 = 300 rad/s is on the
  /// upper bound of the corners, `SynthesisOptions::corner_max_rad_s`").
  std::vector<std::string> on_bounds;
};

SynthesisResult synthesize(const std::vector<model::Plant>& plants, const DesignSpecs& specs,
                           const SynthesisOptions& options, const model::Compensator* baseline);

}  // namespace loopsmith::design
