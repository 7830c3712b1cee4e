// What design-comp does, as one call: a compensator for a plant set, synthesized
// (design/synthesis.hpp) or given, judged on every plant, then discretized for the loop's rate
// and judged again as it runs there; and the gain file's joint that records it.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "loopsmith/analysis/uncertainty.hpp"
#include "loopsmith/runtime/hardware.hpp"
#include "loopsmith/design/synthesis.hpp"
#include "loopsmith/model/compensator.hpp"
#include "loopsmith/model/discrete_compensator.hpp"
#include "loopsmith/model/gains.hpp"
#include "loopsmith/model/plant.hpp"

namespace loopsmith::design {

/// The runtime settings a gain file's joint carries beside its compensator.
struct RuntimeSettings {
  double output_limit_counts = runtime::kDacMaxCounts;  ///< the command saturates here. Unit: [counts]
  double integral_limit_counts = 1000.0;     ///< clamp on the integral term. Unit: [counts]
  double integral_sign_change_factor = 0.0;  ///< the integral is multiplied by this when the error changes sign
  /// Throws UsageError naming the field that breaks a rule.
  void validate() const;
};

struct CompensatorDesignOptions {
  DesignSpecs specs;                  ///< specs.sample_rate_hz > 0: judged as the loop runs
  Objective objective = Objective::kCrossover;
  SynthesisOptions synthesis;         ///< used when no design is given
  model::DiscretizeOptions discretize;
  /// Design for the identification's uncertainty (design-comp --confidence): the design is made on
  /// the plants and each uncertain plant's region of this probability (analysis::region_axis_plants),
  /// and passes only when, as it runs, the probabilistic checks hold on the plants' clouds: GM and
  /// PM lower bounds, the drive peak's upper bound (analysis::check_requirements, check_drive).
  std::optional<analysis::UncertaintyOptions> confidence;
  /// Throws UsageError naming the field that breaks a rule.
  void validate() const;
};

struct CompensatorDesign {
  /// Synthesized parameters that ended on a bound of the search (SynthesisResult::on_bounds).
  std::vector<std::string> on_bounds;
  bool synthesized = false;      ///< false: the design was given
  int evaluations = 0;           ///< of the synthesis
  model::Compensator design;     ///< the chosen compensator (continuous)
  Evaluation evaluation;         ///< its figures, continuous (or by Tustin at the rate)
  std::optional<model::Compensator> baseline;
  std::optional<Evaluation> baseline_evaluation;
  std::optional<model::DiscreteCompensator> discrete;     ///< with a sample rate: what the loop runs
  std::optional<Evaluation> running;                      ///< ... and its figures
  model::DiscretizationError discretization_error;        ///< discrete against continuous, to Nyquist/5
  model::DiscretizationError discretization_error_nyquist;  ///< ... to Nyquist, where a map can go wrong
  /// Not empty when the map asked for made the running loop worse than Tustin's on a checked
  /// figure, and Tustin's was taken instead: what was worse, by how much.
  std::string discretization_fallback;
  /// With options.confidence: the plants added for the region (named after theirs), the intervals
  /// of the loop as it runs on the plants' clouds, and the probabilistic checks that failed.
  std::size_t region_plants = 0;
  std::optional<analysis::UncertaintyResult> intervals;
  std::optional<analysis::DriveUncertaintyResult> drive_intervals;
  std::vector<std::string> confidence_failures;
  /// The figures the verdict is on: the running loop's when there is one.
  const Evaluation& verdict() const { return running ? *running : evaluation; }
  bool pass() const { return verdict().feasible && confidence_failures.empty(); }
};

/// given: a design to check instead of synthesizing one; baseline: shown beside it and a start
/// of the search. Names of given designs default to `given_name` / `baseline_name`.
CompensatorDesign design_compensator(const std::vector<model::Plant>& plants, const CompensatorDesignOptions& options,
                                     const model::Compensator* given, const model::Compensator* baseline);

/// The gain file's joint for a design that has a discrete form (a sample rate).
model::GainFileJoint gain_file_joint(const CompensatorDesign& d, const CompensatorDesignOptions& options,
                                     const RuntimeSettings& runtime, const std::string& joint_name,
                                     const std::string& plant_set);

/// Adds or replaces (by name) a joint in a gain file.
void put_joint(model::GainFile& file, model::GainFileJoint joint);

}  // namespace loopsmith::design
