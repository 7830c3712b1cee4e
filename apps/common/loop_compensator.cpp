#include "common/loop_compensator.hpp"

#include <cmath>
#include <fmt/format.h>

#include "common/tool.hpp"
#include "loopsmith/error.hpp"

namespace loopsmith::app {

io::LoopCompensator read_loop_compensator(const std::string& path, const std::string& joint, double* sample_rate_hz) {
  io::LoopCompensator lc;
  try {
    lc = io::read_loop_compensator(path, joint);
  } catch (const InputError& e) {
    // The library names its field; every tool that calls this names it by its flag.
    throw InputError(e.file(), e.line(), translate(e.message(), {{"LoopCompensator::joint", "--joint NAME"}}));
  }
  if (!lc.discrete) {
    if (!joint.empty())
      throw UsageError(fmt::format("--joint {}: {} is a compensator file, not a gain file", joint, path));
    return lc;
  }
  if (*sample_rate_hz > 0.0 && !model::runs_at(*lc.discrete, *sample_rate_hz))
    throw UsageError(fmt::format("--sample-rate {:g} Hz: joint '{}' of {} runs at {:g} Hz, and the loop that is checked "
                                 "is the loop that runs (leave --sample-rate out)",
                                 *sample_rate_hz, lc.joint, path, lc.sample_rate_hz));
  *sample_rate_hz = lc.sample_rate_hz;
  return lc;
}

}  // namespace loopsmith::app
