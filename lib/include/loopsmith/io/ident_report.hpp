// What `sweep analyze` and `fit-plant` write: fitted plant sets (TOML, the plant-set format with
// the fit statistics added), JSON, a table, and Bode charts (SVG) of data and models.
#pragma once

#include <string>
#include <vector>

#include "loopsmith/ident/fit.hpp"
#include "loopsmith/ident/frf.hpp"
#include "loopsmith/io/plant_set.hpp"

namespace loopsmith::io {

struct FittedPlant {
  std::string name;                  ///< plant name (the input's file stem by default)
  std::string source;                ///< input file
  ident::FrequencyResponse frf;      ///< the data the model is compared with
  ident::PlantFit fit;
  double sample_rate_hz = 0.0;       ///< rate the model was fitted at (0: continuous). Unit: [Hz]
  double clipped_fraction = 0.0;     ///< of the log's command at the DAC limit
};

/// Plant set TOML: name, num, den, poles, velocity_gain, wn_rad_s, zeta, then [plant.fit] and
/// [plant.stddev]; read back by parse_plant_set (which ignores the extras).
std::string fitted_plants_toml(const std::vector<FittedPlant>& plants);
/// {"plants": [{"name", "num", "den", "poles", "velocity_gain", "wn_rad_s", "zeta", "fit", "stddev"}]}
std::string fitted_plants_json(const std::vector<FittedPlant>& plants);
/// One row a plant; with reference plants (same order), each fit beside its reference and the
/// differences in percent.
std::string fitted_plants_table(const std::vector<FittedPlant>& plants, const std::vector<Plant>* reference = nullptr);
/// Bode chart (magnitude over phase) of each plant's data (markers) and model (line).
std::string fit_bode_svg(const std::vector<FittedPlant>& plants);
/// Bode chart of frequency responses alone (`sweep analyze --svg`).
std::string frf_bode_svg(const std::vector<ident::FrequencyResponse>& frfs, const std::string& title);

}  // namespace loopsmith::io
