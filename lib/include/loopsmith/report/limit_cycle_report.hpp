// What `df-limitcycle` prints and writes: the family table of Fig. 8 (every plant and ratio),
// its JSON, and the Nichols chart of the loops with the -1/N(A) curves and the cycles marked.
#pragma once

#include <string>
#include <vector>

#include "loopsmith/analysis/friction_from_cycle.hpp"
#include "loopsmith/analysis/limit_cycle.hpp"
#include "loopsmith/analysis/uncertainty.hpp"

namespace loopsmith::report {

/// intervals: with df-limitcycle --confidence, each cycle's amplitude interval (a section after
/// the table; "interval", "lost_fraction" and "events" in each cycle's JSON).
std::string limit_cycle_table(const std::vector<analysis::LimitCycleCase>& cases, bool exact, bool simulated,
                              const analysis::CycleUncertaintyResult* intervals = nullptr);
/// against: with df-limitcycle --against, its JSON object (hunting_check_json) as "against".
std::string limit_cycle_json(const std::vector<analysis::LimitCycleCase>& cases, double sample_rate_hz,
                             const analysis::CycleUncertaintyResult* intervals = nullptr, const std::string& against = "");

/// df-limitcycle --hunt: the measured cycle, the friction found and the loop's cycle with it, the
/// plant set's own friction against it (`agreement`, where the plant set carries one), and the
/// plant set's [plant.friction] to paste; its JSON ("plant_set_friction": null without).
std::string hunt_table(const std::string& plant, const std::string& log, const analysis::HuntingCycle& measured,
                       const analysis::FrictionFromCycle& found, const analysis::FrictionAgreement* agreement = nullptr);
std::string hunt_json(const std::string& plant, const std::string& log, const analysis::HuntingCycle& measured,
                      const analysis::FrictionFromCycle& found, const analysis::FrictionAgreement* agreement = nullptr);

/// df-limitcycle --against: the section after the table (the log's cycle, the prediction, the
/// verdict), and the JSON object that is the document's "against".
std::string hunting_check_text(const std::string& plant, const std::string& log, const analysis::HuntingCheck& check);
std::string hunting_check_json(const std::string& plant, const std::string& log, const analysis::HuntingCheck& check);

/// loops: each plant's L(jw); critical: each element's -1/N(A).
std::string limit_cycle_svg(const std::vector<analysis::NicholsCurve>& loops, const std::vector<analysis::NicholsCurve>& critical,
                            const std::vector<analysis::LimitCycleCase>& cases, const std::string& title);

}  // namespace loopsmith::report
