// A recorded log replayed as a joint's I/O (`servo-run --io replay`): each period reads the next
// logged measurement, the commands are only recorded, and the log's reference, when it has one,
// is the trajectory. Replaying a run's own log reproduces its commands.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "loopsmith/model/log_table.hpp"
#include "loopsmith/runtime/executive.hpp"
#include "loopsmith/runtime/trajectory.hpp"

namespace loopsmith::sim {

class ReplayIo final : public runtime::JointIo {
 public:
  /// y: the measurements, one a period; held at its last value after the end.
  explicit ReplayIo(std::vector<double> y) : y_(std::move(y)) {}
  double read() noexcept override { return last_ = k_ < y_.size() ? y_[k_++] : y_.back(); }
  void write(double) noexcept override {}
  std::size_t periods() const noexcept { return y_.size(); }
  /// The measurement the loop read last: where the replayed joint ended. Unit: [rad]
  double last_read() const noexcept { return last_; }

 private:
  std::vector<double> y_;
  std::size_t k_ = 0;
  double last_ = 0.0;
};

struct Replay {
  std::vector<double> y;                          ///< the measurements. Unit: [rad]
  std::optional<runtime::Trajectory> reference;   ///< the logged reference, one point a period
  double duration_s = 0.0;                        ///< the log's length at the loop's period. Unit: [s]
};

/// The measurement column (and the reference column, when the log has it) of a recorded log,
/// at the loop's sample time. InputError naming the column when the measurement is missing, and
/// when the log's time column `t` is missing, not uniform, or of another period than the loop's
/// (to 1e-3 relative).
Replay load_replay(const model::LogTable& log, const std::string& measurement_column,
                   const std::string& reference_column, double sample_time_s);

}  // namespace loopsmith::sim
