// A plant and a plant set: the "groups of linear models" of [HDTS] section 3, each the
// transfer function from the valve command [counts] to the joint position [rad] at one
// operating condition (posture, command level, oil temperature). Every analysis judges a
// design on a whole set. Read and written by io/plant_set.hpp.
#pragma once

#include <complex>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "loopsmith/lti/transfer_function.hpp"
#include "loopsmith/lti/zpk.hpp"

namespace loopsmith::model {

/// What is known of a plant's coefficients: a covariance over some of its num and den
/// coefficients (fit-plant's [plant.covariance], in the parameters it fitted), or a hand-written
/// plant's independent standard deviations ([plant.stddev] num and den). The figures' intervals
/// (analysis/uncertainty.hpp) come from it.
struct PlantUncertainty {
  struct Coefficient {
    bool numerator = true;  ///< num, else den
    std::size_t index = 0;  ///< into the array as written (descending powers)
  };
  std::vector<Coefficient> parameters;
  std::vector<double> covariance;  ///< row-major, parameters.size() squared
  bool independent = false;        ///< from standard deviations alone (a diagonal covariance)
  /// "num[0]", "den[2]": how the plant set names parameter i.
  std::string name(std::size_t i) const;
};

/// [plant.friction]: the joint's stick-slip friction with compliance, as df-limitcycle defines it
/// (model/nonlinearity.hpp), measured or estimated for this plant.
struct PlantFriction {
  double coulomb_deflection_rad = 0.0;  ///< d = F_c / k. Unit: [rad]
  double stiction_ratio = 1.0;          ///< F_s / F_c, >= 1
  double coulomb_deflection_stddev = std::numeric_limits<double>::quiet_NaN();  ///< Unit: [rad]; NaN: not given
  double stiction_ratio_stddev = std::numeric_limits<double>::quiet_NaN();
};

struct Plant {
  std::string name;                                   ///< `name`, or "plant N" when absent
  lti::TransferFunction tf;                           ///< position [rad] over command [counts]
  std::vector<std::complex<double>> reference_poles;  ///< `reference_poles`, if given. Unit: [rad/s]
  /// `delay_s`: the command reaches the plant this late (transport, valve), P(s) = tf(s) e^{-s delay}.
  double delay_s = 0.0;  ///< Unit: [s]
  int line = 0;          ///< line of the [[plant]] header in its file
  std::optional<PlantUncertainty> uncertainty;  ///< absent: the plant is taken as exact
  /// [plant.conditions]: the operating condition the plant was measured at, as named groups
  /// (posture = "stowed", temperature = "cold", command = "high"), by condition name.
  std::vector<std::pair<std::string, std::string>> conditions;
  std::optional<PlantFriction> friction;  ///< [plant.friction], when given
  /// Why a plant written by fit-plant has no usable uncertainty (its [plant.stddev] are marginal
  /// deviations of correlated coefficients, without [plant.covariance]); empty otherwise.
  std::string uncertainty_refused;

  /// P(jw), with the delay. Unit: [rad/count]
  std::complex<double> at(double w_rad_s) const noexcept;
};

struct PlantSet {
  std::string source;  ///< the file it was read from
  std::vector<Plant> plants;
};

/// The groups of a plant set's operating conditions: for each condition (in the order they first
/// appear) and each of its values, the indices of the plants measured there.
struct ConditionGroup {
  std::string condition, value;
  std::vector<std::size_t> plants;
};
std::vector<ConditionGroup> condition_groups(const std::vector<Plant>& plants);

/// The plant's transfer function with the uncertain parameters moved by delta (one a parameter,
/// in the order of uncertainty->parameters).
lti::TransferFunction perturbed(const Plant& plant, const double* delta);
/// The same coefficients, ascending, into num and den (no transfer function made: the Monte
/// Carlo's fast route takes them so).
void perturbed_coefficients(const Plant& plant, const double* delta, std::vector<double>& num, std::vector<double>& den);

/// The most samples of delay a sampled loop or a simulation holds (each is a state of the
/// sampled plant; a loop at 1 kHz with 32 ms of transport is at it).
inline constexpr int kMaxDelaySamples = 32;

/// The plant as a loop sees it, in factored form: continuous (sample_time_s = 0), with its
/// delay_s plus extra_delay_s; or under the DAC's zero-order hold at sample_time_s, its input
/// delay_s + extra_delay_s late: whole samples exactly z^-1 each, a fraction of one by the
/// modified z-transform (lti::sampled_plant). extra_delay_s is what the loop adds to every
/// plant: a compensator's delay_s, the computation's compute_delay_samples periods. UsageError
/// naming the plant when the delay is more than kMaxDelaySamples samples.
lti::Zpk loop_plant(const Plant& plant, double sample_time_s, double extra_delay_s = 0.0);

/// A delay an option gives (`field` names it): UsageError unless a finite time >= 0 s.
void require_delay(double delay_s, const char* field);

/// The samples of state a delay needs at sample_time_s (whole samples, and one more for a
/// fraction); UsageError naming `what` over kMaxDelaySamples.
int delay_samples(double delay_s, double sample_time_s, const std::string& what);

/// The plant of that name, or nullptr: the one way every tool picks a plant by name.
const Plant* find_plant(const std::vector<Plant>& plants, const std::string& name);

/// The plant of that name in a set (the first when name is empty); InputError naming the set's
/// file and listing its plants when there is none.
const Plant& pick_plant(const PlantSet& set, const std::string& name);

/// A plant that is to run as a joint in a simulation must be strictly proper (a direct
/// feedthrough, den = [1], would answer the command in the same period): InputError naming
/// source and the plant's line otherwise.
void require_strictly_proper(const Plant& plant, const std::string& source);

}  // namespace loopsmith::model
