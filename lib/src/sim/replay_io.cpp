#include "loopsmith/sim/replay_io.hpp"

namespace loopsmith::sim {

Replay load_replay(const model::LogTable& log, const std::string& y_col, const std::string& r_col, double T) {
  Replay r;
  r.y = log.get(y_col, "choose another with `Replay::measurement_column`");
  if (const auto* ref = log.find(r_col)) {
    runtime::Trajectory t;
    t.kind = runtime::Trajectory::Kind::kTable;
    for (std::size_t k = 0; k < ref->size(); ++k) {
      t.t.push_back(static_cast<double>(k) * T);
      t.r.push_back((*ref)[k]);
    }
    r.reference = std::move(t);
  }
  r.duration_s = static_cast<double>(r.y.size()) * T;
  return r;
}

}  // namespace loopsmith::sim
