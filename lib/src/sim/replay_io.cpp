#include "loopsmith/sim/replay_io.hpp"

#include <cmath>
#include <numbers>
#include <fmt/format.h>

#include "loopsmith/error.hpp"
#include "loopsmith/io/log_csv.hpp"

namespace loopsmith::sim {

void to_resolver_counts(std::vector<double>& y, int bits) {
  const double n = std::ldexp(1.0, bits), count = 2.0 * std::numbers::pi / n;
  for (double& v : y) {
    const double c = std::round(v / count);
    v = c - n * std::floor(c / n);
  }
}

Replay load_replay(const model::LogTable& log, const std::vector<ReplayColumns>& columns, double T) {
  Replay r;
  for (const auto& c : columns) r.y.push_back(log.get(c.measurement, "choose another with `Replay::measurement_column`"));
  // The log's own clock is checked against the loop's: a log taken at 200 Hz replayed by a
  // 120 Hz gain file would feed each period a measurement from another time.
  log.get("t", "a replayed log needs its time column `t` (s), to be checked against the gain file's rate");
  const double logged_T = io::check_uniform_time(log, "t");
  if (!(std::abs(logged_T - T) <= 1e-3 * T))
    throw InputError(log.source, log.header_line,
                     fmt::format("the log's period is {:.6g} s ({:.6g} Hz), the gain file's {:.6g} s ({:.6g} Hz): "
                                 "replayed at the gain file's rate, every measurement would come at the wrong time",
                                 logged_T, 1.0 / logged_T, T, 1.0 / T));
  for (const auto& c : columns) {
    r.reference.emplace_back();
    if (const auto* ref = log.find(c.reference)) {
      runtime::Trajectory t;
      t.kind = runtime::Trajectory::Kind::kTable;
      for (std::size_t k = 0; k < ref->size(); ++k) {
        t.t.push_back(static_cast<double>(k) * T);
        t.r.push_back((*ref)[k]);
      }
      r.reference.back() = std::move(t);
    }
  }
  r.duration_s = r.y.empty() ? 0.0 : static_cast<double>(r.y.front().size()) * T;
  return r;
}

}  // namespace loopsmith::sim
