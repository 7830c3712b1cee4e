// Plant set TOML (DESIGN.md, "groups of linear models"): one [[plant]] table per plant with
// `name`, `num` and `den`, coefficients in descending powers of s. Table 1's first plant:
//   [[plant]]
//   name = "posture 1"
//   num = [0.0005311]
//   den = [0.0007501, 0.01935, 1.0, 0.0]
// Optional `reference_poles = [[re, im], ...]` keeps a published pole list beside the model.
// Other keys (fit statistics and the like) are kept by their writers and ignored here.
#pragma once

#include <complex>
#include <string>
#include <string_view>
#include <vector>

#include "loopsmith/lti/transfer_function.hpp"

namespace loopsmith::io {

struct Plant {
  std::string name;                                   ///< `name`, or "plant N" when absent
  lti::TransferFunction tf;                           ///< position [rad] over command [counts]
  std::vector<std::complex<double>> reference_poles;  ///< `reference_poles`, if given. Unit: [rad/s]
  int line = 0;                                       ///< line of the [[plant]] header
};

struct PlantSet {
  std::string source;  ///< file it was read from
  std::vector<Plant> plants;
};

/// Validates as it reads: num and den present, arrays of finite numbers, nonzero leading
/// coefficients, proper (deg num <= deg den). Violations throw InputError(file, line, rule).
PlantSet parse_plant_set(std::string_view text, const std::string& source);
PlantSet read_plant_set(const std::string& path);
/// The plants of several files, in order (what every tool taking PLANTS.toml... reads).
std::vector<Plant> read_plant_sets(const std::vector<std::string>& paths);

/// A checked transfer function from descending coefficient arrays (the rules above); `where`
/// names it in messages ("plant 2", "[compensator]").
lti::TransferFunction checked_transfer_function(const std::vector<double>& num, const std::vector<double>& den,
                                                const std::string& source, int line, const std::string& where);

/// The plant set as TOML, in the format parse_plant_set reads.
std::string format_plant_set(const PlantSet& set);

}  // namespace loopsmith::io
