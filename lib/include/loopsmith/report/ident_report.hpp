// What `sweep analyze` and `fit-plant` print and draw: fitted plants as JSON and as a table
// (beside reference plants), and Bode charts (SVG) of data and models. The fitted plant set
// itself is a file format: io/plant_set.hpp.
#pragma once

#include <string>
#include <vector>

#include "loopsmith/ident/frf.hpp"
#include "loopsmith/model/plant.hpp"
#include "loopsmith/model/plant_fit.hpp"

namespace loopsmith::report {

/// {"plants": [{"name", "num", "den", "poles", "velocity_gain", "wn_rad_s", "zeta", "fit", "stddev"}]}
std::string fitted_plants_json(const std::vector<model::FittedPlant>& plants);
/// One row a plant; with reference plants (same order), each fit beside its reference and the
/// differences in percent.
std::string fitted_plants_table(const std::vector<model::FittedPlant>& plants, const std::vector<model::Plant>* reference = nullptr);
/// `sweep analyze --diagnose`: the response's change from the lowest level to the highest at each
/// frequency, with its scatter and the paper's verdict (ident::level_diagnosis), and a summary.
std::string level_diagnosis_table(const ident::LevelDiagnosis& d);
/// The diagnosis in one phrase for a warning ("hysteresis-type (phase lag, area) at 12 frequencies
/// (2 to 30 rad/s), ..."), or empty where every point is linear within its scatter.
std::string level_diagnosis_summary(const ident::LevelDiagnosis& d);

/// "the response carries nothing at N of M frequencies (... rad/s): ..." where the joint never
/// moved beyond the resolver (ident::motionless_points), empty where it always did.
std::string motionless_summary(const model::FrequencyResponse& f);
/// Where the fit's resonance (wn) lies more than 10 % above every frequency the joint moved at
/// (a resolver count at least, where the log says so), the warning that the data do not
/// determine it (a sticky joint swept too gently stops moving below it); else "".
std::string unsupported_mode_summary(const model::FittedPlant& p);

/// Where a stepped sine's response is not linear (ident::distorted_points), in one phrase for a
/// warning ("the response is not linear at 5 of 30 frequencies (2, 2.321 rad/s): ..."), or empty.
std::string distortion_summary(const model::FrequencyResponse& f);

/// Where a friction fit's standard deviations came from (fit-plant --bootstrap): the refits, the
/// noise and counts they were simulated with, the curvature's figures they replace and the
/// refits' mean off the fit; empty without a bootstrap.
std::string bootstrap_summary(const model::PlantFit& f);

/// A fit in one line: num, den (and the time-domain bias and start), for a message.
std::string describe_fit(const model::PlantFit& f);
/// Bode chart (magnitude over phase) of each plant's data (markers) and model (line).
std::string fit_bode_svg(const std::vector<model::FittedPlant>& plants);
/// Bode chart of frequency responses alone (`sweep analyze --svg`).
std::string frf_bode_svg(const std::vector<model::FrequencyResponse>& frfs, const std::string& title);

}  // namespace loopsmith::report
