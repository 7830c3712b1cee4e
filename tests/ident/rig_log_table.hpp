// A simulated rig log as the table `sweep analyze` would read from its CSV (tests only).
#pragma once

#include <string>
#include <vector>

#include "loopsmith/ident/rig_sim.hpp"
#include "loopsmith/io/log_csv.hpp"

namespace loopsmith::test {

/// Columns t, u, y, and r when the log has one, and w_rad_s when given; rows on lines 2...
inline model::LogTable rig_log_table(const model::RigLog& log, const std::vector<double>* w_step = nullptr,
                                  const std::string& source = "log.csv") {
  model::LogTable t;
  t.source = source;
  t.names = {"t", "u", "y"};
  t.columns = {log.t, log.u, log.y};
  if (!log.r.empty()) {
    t.names.push_back("r");
    t.columns.push_back(log.r);
  }
  if (w_step) {
    t.names.push_back("w_rad_s");
    t.columns.push_back(*w_step);
  }
  for (std::size_t k = 0; k < log.t.size(); ++k) t.lines.push_back(static_cast<int>(k) + 2);
  return t;
}

}  // namespace loopsmith::test
