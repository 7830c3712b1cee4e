// A plant and a plant set: the "groups of linear models" of [HDTS] section 3, each the
// transfer function from the valve command [counts] to the joint position [rad] at one
// operating condition (posture, command level, oil temperature). Every analysis judges a
// design on a whole set. Read and written by io/plant_set.hpp.
#pragma once

#include <complex>
#include <string>
#include <vector>

#include "loopsmith/lti/transfer_function.hpp"

namespace loopsmith::model {

struct Plant {
  std::string name;                                   ///< `name`, or "plant N" when absent
  lti::TransferFunction tf;                           ///< position [rad] over command [counts]
  std::vector<std::complex<double>> reference_poles;  ///< `reference_poles`, if given. Unit: [rad/s]
  int line = 0;                                       ///< line of the [[plant]] header in its file
};

struct PlantSet {
  std::string source;  ///< the file it was read from
  std::vector<Plant> plants;
};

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
