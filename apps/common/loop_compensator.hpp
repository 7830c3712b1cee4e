// `-c FILE [--joint NAME] [--sample-rate HZ]` of the tools that check a loop (nichols, qft-drive,
// df-limitcycle): the loop that is checked is the loop that runs. A gain file's joint brings the
// sections it runs and its rate; a --sample-rate that is not that rate is refused (exit 2), as
// is --joint with a compensator file.
#pragma once

#include <string>

#include "loopsmith/io/compensator_file.hpp"

namespace loopsmith::app {

/// sample_rate_hz: the flag's value (0 when not given), replaced by the gain file's rate.
io::LoopCompensator read_loop_compensator(const std::string& path, const std::string& joint, double* sample_rate_hz);

}  // namespace loopsmith::app
