// What `df-limitcycle` prints and writes: the family table of Fig. 8 (every plant and ratio),
// its JSON, and the Nichols chart of the loops with the -1/N(A) curves and the cycles marked.
#pragma once

#include <string>
#include <vector>

#include "loopsmith/analysis/limit_cycle.hpp"

namespace loopsmith::io {

struct LimitCycleCase {
  std::string plant;
  double ratio = 0.0;  ///< stiction / Coulomb (0 when another element is used)
  std::string element;
  analysis::LimitCycleResult result;
  /// Where each cycle sits on the Nichols chart (the loop's phase branch): (phase deg, gain dB).
  std::vector<std::pair<double, double>> markers;
};

std::string limit_cycle_table(const std::vector<LimitCycleCase>& cases, bool exact, bool simulated);
std::string limit_cycle_json(const std::vector<LimitCycleCase>& cases, double sample_rate_hz);

struct NicholsCurve {
  std::string name;
  std::vector<double> phase_deg, gain_db;
};
/// loops: each plant's L(jw); critical: each element's -1/N(A).
std::string limit_cycle_svg(const std::vector<NicholsCurve>& loops, const std::vector<NicholsCurve>& critical,
                            const std::vector<LimitCycleCase>& cases, const std::string& title);

}  // namespace loopsmith::io
