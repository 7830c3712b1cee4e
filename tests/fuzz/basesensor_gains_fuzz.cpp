// The base-sensor gain-file reader, and the runtime controller made from what it accepts (one
// period on a resting arm's wrench: the gains it lets through must run to finite commands).
#include <array>
#include <cmath>

#include "fuzz_target.hpp"
#include "loopsmith/error.hpp"
#include "loopsmith/io/basesensor_gains.hpp"

namespace {
void run_one_period(const loopsmith::model::BaseSensorGainFile& g) {
  using namespace loopsmith::runtime;
  BaseSensorController<3> c(BaseSensorEstimator<3>(titan_ii_links()), g.joints, g.sample_time_s);
  Wrench w;
  w.force.z() = -755.0;
  c.start(w);
  const std::array<double, 3> q_d{0.0, 0.5, -1.0}, q{0.0, 0.5, -0.99};
  std::array<double, 3> u{};
  c.step(q_d, q, w, u);
  for (double v : u)
    if (!(std::abs(v) <= g.joints.output_limit_counts)) __builtin_trap();
}
}  // namespace

LOOPSMITH_FUZZ_TARGET({ run_one_period(loopsmith::io::parse_basesensor_gains(text, "fuzz.toml")); })
