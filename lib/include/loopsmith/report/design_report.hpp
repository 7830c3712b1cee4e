// What `design-comp` prints: the design beside its baseline (parameters, worst figures and
// where), the discrete form the gain file holds and its figures on every plant, and where the
// gain file went; as a table or as one JSON document.
#pragma once

#include <string>

#include "loopsmith/design/compensator_design.hpp"

namespace loopsmith::report {

/// Where the gain file went (path empty: none asked for).
struct GainFileNote {
  std::string path;
  std::string joint;
  bool written = false;
};

std::string design_table(const design::CompensatorDesign& d, const design::CompensatorDesignOptions& o,
                         const std::string& plant_set, std::size_t plant_count, unsigned seed,
                         const GainFileNote& gains);
std::string design_json(const design::CompensatorDesign& d, const design::CompensatorDesignOptions& o,
                        const std::string& plant_set, const GainFileNote& gains);

}  // namespace loopsmith::report
