// Plant set TOML (loopsmith-files(5)): one [[plant]] table per plant with `name`, `num` and
// `den`, coefficients in descending powers of s. [HDTS] Table 1's first plant:
//   [[plant]]
//   name = "posture 1"
//   num = [0.0005311]
//   den = [0.0007501, 0.01935, 1.0, 0.0]
// Optional `reference_poles = [[re, im], ...]` keeps a published pole list beside the model.
// A fitted plant set (fit-plant's output) adds the fit's figures and a [plant.fit] and a
// [plant.stddev] table.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "loopsmith/model/plant.hpp"
#include "loopsmith/model/plant_fit.hpp"

namespace loopsmith::io {

/// Validates as it reads: num and den present, arrays of finite numbers, nonzero leading
/// coefficients, proper (deg num <= deg den). Violations throw InputError(file, line, rule).
model::PlantSet parse_plant_set(std::string_view text, const std::string& source);
model::PlantSet read_plant_set(const std::string& path);
/// The plants of several files, in order (what every tool taking PLANTS.toml... reads).
std::vector<model::Plant> read_plant_sets(const std::vector<std::string>& paths);

/// A checked transfer function from descending coefficient arrays (the rules above); `where`
/// names it in messages ("plant 2", "[compensator]").
lti::TransferFunction checked_transfer_function(const std::vector<double>& num, const std::vector<double>& den,
                                                const std::string& source, int line, const std::string& where);

/// The plant set as TOML, in the format parse_plant_set reads.
std::string format_plant_set(const model::PlantSet& set);

/// A fitted plant set: name, num, den, poles, velocity_gain, wn_rad_s, zeta, then [plant.fit]
/// and [plant.stddev]; read back by parse_plant_set.
std::string format_fitted_plant_set(const std::vector<model::FittedPlant>& plants);

}  // namespace loopsmith::io
