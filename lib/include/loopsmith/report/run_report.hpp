// What servo-run prints and draws: the loop statistics of a run (a line, or JSON), and a chart
// of its log (t, r, y, u, ... per joint): references and positions over time, and the commands below.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "loopsmith/model/log_table.hpp"
#include "loopsmith/runtime/udp_io.hpp"
#include "loopsmith/session/servo_session.hpp"
#include "loopsmith/sim/arm_sim.hpp"

namespace loopsmith::report {

/// The log of the joints (names, in the log's order: columns r, y, u for one, r_<joint>, ...
/// for several). InputError when the log lacks t or a joint's r, y or u.
std::string run_log_svg(const model::LogTable& log, const std::vector<std::string>& joints, const std::string& title);

/// What servo-run knows of one joint beside the loop's statistics.
struct JointSummary {
  std::string simulated_by;                   ///< sim: the plant (or "Titan II")
  std::optional<double> final_position_rad;   ///< where the backend knows it. Unit: [rad]
  std::optional<sim::TrueTracking> true_tracking;  ///< sim: the true angle's error
};

/// A run as servo-run reports it.
struct RunSummary {
  session::ServoRunResult run;
  bool lockstep = false;
  bool stopped_by_signal = false;
  std::vector<JointSummary> joints;           ///< in the loop's order
  const runtime::UdpCounters* udp = nullptr;  ///< the udp backend's counters
};

/// "600 periods in 0.004 s (1.5e+05 periods/s) lockstep; overruns 0, faults 0, ...", then one
/// clause a joint when there are several.
std::string run_stats_line(const RunSummary& s);
/// {"periods", "duration_s", "wall_time_s", "lockstep", "overruns", "faults", "reloads",
/// "arm_fault_period", "log_dropped", "jitter_us": {"p50", "p99", "max"}, "final_position_rad"
/// (a single joint's; null for several), "stopped_by_signal", "udp", "joints": [{"name",
/// "simulated_by", "fault_periods", "saturated_periods", "rms_error_rad", "max_error_rad",
/// "final_position_rad", "true_rms_error_rad", "true_max_error_rad"}]}
std::string run_stats_json(const RunSummary& s);

}  // namespace loopsmith::report
