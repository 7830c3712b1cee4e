// Friction from the cycle a joint hunts in ([HDTS] predicted the cycle from the friction; this
// runs it backwards): from a closed-loop log of the joint hunting at rest under a known
// compensator, the Coulomb deflection d and the stiction ratio r of the stick-slip element that
// make the loop as it runs (analysis/cycle_simulation.hpp: the sampled loop, the gain file's
// sections and servo rules, the element on the actuator's path) settle into the measured cycle.
//
// Why it is well posed: without the servo's whole counts and limits the loop is linear but for
// the element, and the element is homogeneous (d scaled by c scales its output by c for inputs
// scaled by c), so the cycle's frequency depends on r alone and its amplitude is d times a
// function of r. The solve scans r for the measured frequency, scales d to the measured
// amplitude, then refines both on the loop with its rules (which make the homogeneity only
// approximate) until the simulated cycle is the measured one to 0.2 %.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "loopsmith/analysis/cycle_simulation.hpp"
#include "loopsmith/analysis/limit_cycle.hpp"
#include "loopsmith/model/plant.hpp"

namespace loopsmith::analysis {

/// A hunting cycle as a log shows it.
struct HuntingCycle {
  double joint_amplitude_rad = 0.0;  ///< half the peak-to-peak a period, the mean over the periods. Unit: [rad]
  double w_rad_s = 0.0;              ///< 2 pi / the mean period. Unit: [rad/s]
  int periods = 0;                   ///< measured
  double amplitude_spread = 0.0;     ///< (largest - least period amplitude) / the mean
};

/// The settled oscillation of a joint position y sampled every T seconds, over the log's second
/// half: periods between upward crossings of its mid-range, their half peak-to-peak. Throws
/// InputError (naming `source`) where fewer than 4 whole periods or no motion are there, or the
/// oscillation is still growing or dying out (its first and last third of periods more than 5 %
/// apart).
HuntingCycle measure_hunting(const std::vector<double>& y, double sample_time_s, const std::string& source);

/// The position a hunting log's loop holds: its reference r over the log's second half (what
/// measure_hunting measures), which must not change there (InputError naming `source`).
double held_reference(const std::vector<double>& r, const std::string& source);

struct FrictionFromCycle {
  double coulomb_deflection_rad = 0.0;  ///< Unit: [rad]
  double stiction_ratio = 0.0;
  ExactCycle cycle;  ///< the loop's settled cycle at the estimate (simulate_cycle)
  /// The scan: the frequency and the joint amplitude over d each ratio gives the loop.
  struct Point {
    double ratio = 0.0, w_rad_s = 0.0, joint_amplitude_per_deflection = 0.0;
  };
  std::vector<Point> scan;
  /// Read through a resolver the log tells the friction only to a region (friction_from_cycle.cpp
  /// says why): every friction on a grid of 4 % steps whose loop reads the log's cycle, half a step
  /// wider each way; the estimate is the match nearest its centre. None without a resolver.
  struct Region {
    double coulomb_low_rad = 0.0, coulomb_high_rad = 0.0;  ///< Unit: [rad]
    double ratio_low = 0.0, ratio_high = 0.0;
    int matches = 0;         ///< the grid's frictions that read the log's cycle
    double count_rad = 0.0;  ///< the resolver's count. Unit: [rad]
  };
  std::optional<Region> region;
};

/// The least cycle, in resolver counts (half the reading's peak-to-peak), friction_from_cycle reads
/// friction from through a resolver: a reading of one count (two neighbouring counts) is a joint
/// anywhere from half a count to one and a half (12 of 36 measured logs read exactly one count, d
/// from 1.5 to 5 mrad).
inline constexpr double kCountsForFriction = 1.5;

/// d and r from the measured cycle (the header's solve), ratios from 1.05 to 10. With a resolver
/// in the loop (options.resolver_bits) `measured` is the log's reading and the loop's cycle is
/// compared as it reads it, the answer a region (FrictionFromCycle::region). Throws NumericalError
/// where no ratio gives the measured frequency (the scan's range says which), the refinement does
/// not reach 0.2 %, or through a resolver no friction reads the log's cycle or too wide a region
/// does; UsageError for a cycle under kCountsForFriction counts.
FrictionFromCycle friction_from_cycle(const model::Compensator& compensator, const lti::TransferFunction& plant,
                                      const HuntingCycle& measured, const CycleSimOptions& options);

/// Two estimates of one joint's friction against each other (df-limitcycle --hunt on a plant set
/// that carries one, e.g. fit-plant --friction's from a sweep): the plant set's agrees with the
/// hunting log's where it lies in the log's region (through a resolver), else where d and r are
/// both within `tolerance` of the log's.
struct FrictionAgreement {
  model::PlantFriction plant_set;
  bool agrees = false;
  std::string verdict;  ///< one line: what was compared and how it came out
};
FrictionAgreement compare_friction(const FrictionFromCycle& found, const model::PlantFriction& plant_set,
                                   double tolerance = 0.10);

/// The check users need (df-limitcycle --against): the cycle the analysis predicts for a joint,
/// the loop as it runs (the simulated settled cycle: the sampled loop, the gain file's rules,
/// the resolver the rig reads the joint through), against the cycle a log of that joint hunting
/// shows.
struct HuntingCheck {
  HuntingCycle measured;
  double log_quantum_rad = 0.0;      ///< the log's resolver count (0: the log is not quantized). Unit: [rad]
  bool at_log_reference = false;     ///< the simulated loop held the log's reference r
  /// The log's cycle is under kCountsForCheck counts (half its peak-to-peak; without its
  /// reference, kCountsForCheckWithoutReference): nothing checked.
  bool quantizer_dominates = false;
  /// The simulated cycle whose reading (ExactCycle::read_amplitude_rad) is nearest the measured
  /// one; none where every simulation came to rest (or none was predicted).
  std::optional<ExactCycle> predicted;
  double amplitude_error = 0.0, frequency_error = 0.0;  ///< predicted / measured - 1, as the log reads the joint
  double tolerance = 0.10;
  bool passed = false;  ///< both errors within the tolerance
  std::string verdict;  ///< one line: what was compared and how it came out
};

/// The least cycle, in resolver counts (half the reading's peak-to-peak), that check_hunting
/// checks: where the simulated loop held the log's reference (LimitCycleAnalysisOptions::
/// reference_rad), one count; where the log gave none, two. Under it the quantizer dominates
/// (friction_from_cycle.cpp says why).
inline constexpr double kCountsForCheck = 1.0, kCountsForCheckWithoutReference = 2.0;

/// Checks `c`'s simulated cycles (analyze_limit_cycles with simulate) against `measured`, whose
/// log reads the joint in counts of log_quantum_rad (0: exactly); at_log_reference: the
/// simulation held the log's reference. Throws UsageError when the case's element is not a
/// joint's (a relay: no joint amplitude) or it was not simulated.
HuntingCheck check_hunting(const LimitCycleCase& c, const HuntingCycle& measured, double log_quantum_rad,
                           bool at_log_reference, double tolerance = 0.10);

}  // namespace loopsmith::analysis
