// A recorded log replayed as an arm's I/O (`servo-run --io replay`): each period reads every
// joint's next logged measurement, the commands are only recorded, and the log's reference, when it has one,
// is the trajectory. Replaying a run's own log reproduces its commands.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "loopsmith/model/log_table.hpp"
#include "loopsmith/runtime/executive.hpp"
#include "loopsmith/runtime/trajectory.hpp"

namespace loopsmith::sim {

class ReplayIo final : public runtime::ArmIo {
 public:
  /// y[j]: joint j's measurements, one a period; each held at its last value after the end.
  explicit ReplayIo(std::vector<std::vector<double>> y) : y_(std::move(y)), last_(y_.size(), 0.0) {}
  void read(runtime::ArmReading& in) noexcept override {
    for (std::size_t j = 0; j < y_.size() && j < runtime::kMaxJoints; ++j)
      in.position[j] = last_[j] = k_ < y_[j].size() ? y_[j][k_] : y_[j].back();
    ++k_;
  }
  void write(const std::array<double, runtime::kMaxJoints>&) noexcept override {}
  /// The measurement the loop read last: where the replayed joint ended. Unit: [rad]
  double last_read(std::size_t joint) const noexcept { return last_[joint]; }

 private:
  std::vector<std::vector<double>> y_;
  std::vector<double> last_;
  std::size_t k_ = 0;
};

/// Where one joint's measurements (and reference, when the log has it) are in a log.
struct ReplayColumns {
  std::string measurement;  ///< e.g. "y" or "y_elbow"
  std::string reference;    ///< e.g. "r" or "r_elbow"; absent from the log: no logged reference
};

struct Replay {
  std::vector<std::vector<double>> y;                          ///< per joint, the measurements. Unit: [rad]
  std::vector<std::optional<runtime::Trajectory>> reference;   ///< per joint, the logged reference, one point a period
  double duration_s = 0.0;                                     ///< the log's length at the loop's period. Unit: [s]
};

/// A logged angle (the loop's unwrapped reading) as the raw count of a 2^bits resolver again,
/// wrapped into one turn, for a joint whose gain file reads its resolver in counts: exact, the
/// angle being a whole number of counts.
void to_resolver_counts(std::vector<double>& angles_rad, int bits);

/// The measurement columns (and the reference columns, where the log has them) of a recorded log,
/// at the loop's sample time. InputError naming the column when a measurement is missing, and
/// when the log's time column `t` is missing, not uniform, or of another period than the loop's
/// (to 1e-3 relative).
Replay load_replay(const model::LogTable& log, const std::vector<ReplayColumns>& columns, double sample_time_s);

}  // namespace loopsmith::sim
