// What servo-run prints and draws: the loop statistics of a run (a line, or JSON), and a chart
// of its log (t, r, y, u, ...): reference and position over time, and the command below.
#pragma once

#include <string>

#include <optional>

#include "loopsmith/model/log_table.hpp"
#include "loopsmith/runtime/udp_io.hpp"
#include "loopsmith/session/servo_session.hpp"

namespace loopsmith::report {

/// InputError when the log lacks t, r, y or u.
std::string run_log_svg(const model::LogTable& log, const std::string& title);

/// A run as servo-run reports it.
struct RunSummary {
  session::ServoRunResult run;
  bool lockstep = false;
  bool stopped_by_signal = false;
  std::optional<double> final_position_rad;  ///< the joint's, where the backend knows it. Unit: [rad]
  const runtime::UdpCounters* udp = nullptr;  ///< the udp backend's counters
};

/// "600 periods in 0.004 s (1.5e+05 periods/s) lockstep; overruns 0, faults 0, ..."
std::string run_stats_line(const RunSummary& s);
/// {"periods", "duration_s", "wall_time_s", "lockstep", "overruns", "faults", "reloads",
/// "log_dropped", "jitter_us": {"p50", "p99", "max"}, "final_position_rad", "stopped_by_signal", "udp"}
std::string run_stats_json(const RunSummary& s);

}  // namespace loopsmith::report
