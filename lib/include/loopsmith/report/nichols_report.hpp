// What `nichols` prints and writes: the margins table, the JSON document (loopsmith-files(5)'s keys,
// an infinite margin as null), the Nichols curves as CSV, and the Nichols chart as SVG.
#pragma once

#include <string>
#include <vector>

#include "loopsmith/analysis/nichols.hpp"
#include "loopsmith/analysis/uncertainty.hpp"

namespace loopsmith::report {

/// groups: the plant set's operating conditions (model::condition_groups); when there are any, the
/// worst case of each group follows ("conditions" in JSON: [{"condition", "value", "plants",
/// "gain_margin_db": {"worst", "plant"}, "phase_margin_deg": {...}, "ms_db": {...}, "all_stable"}]).
std::string margins_table(const analysis::NicholsResult& r, const analysis::UncertaintyResult* intervals = nullptr,
                          const std::vector<model::ConditionGroup>& groups = {});
std::string margins_json(const analysis::NicholsResult& r, const analysis::UncertaintyResult* intervals = nullptr,
                         const std::vector<model::ConditionGroup>& groups = {});
/// plant,w_rad_s,gain_db,phase_deg; needs the curves.
std::string nichols_csv(const analysis::NicholsResult& r);
/// The chart: every loop with a legend, the critical point, the 0 dB and -180 deg lines,
/// closed-loop M-contours, the margins marked. Needs the curves.
std::string nichols_svg(const analysis::NicholsResult& r, const std::string& title);

}  // namespace loopsmith::report
