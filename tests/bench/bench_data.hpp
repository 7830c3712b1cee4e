// The paper's data the benchmarks run on: Eq. 1 and the Table 1 plants ([HDTS]).
#pragma once

#include <vector>

#include "loopsmith/io/compensator_file.hpp"
#include "loopsmith/lti/transfer_function.hpp"

namespace loopsmith::bench {

inline model::Compensator eq1() {
  model::Compensator c;
  c.name = "Eq. 1";
  c.gain = 10000.0;
  c.zeros_rad_s = {0.2};
  c.poles_rad_s = {0.06, 15.0};
  c.ki = 100.0;
  c.tf = lti::TransferFunction::from_compensator_form(c.gain, c.zeros_rad_s, c.poles_rad_s, c.ki);
  return c;
}

inline std::vector<lti::TransferFunction> table1() {
  return {{lti::Polynomial{0.0005311}, lti::Polynomial{0.0007501, 0.01935, 1.0, 0.0}},
          {lti::Polynomial{0.0006001}, lti::Polynomial{0.0007029, 0.007587, 1.0, 0.0}},
          {lti::Polynomial{0.0004086}, lti::Polynomial{0.0006057, 0.02369, 1.0, 0.0}},
          {lti::Polynomial{0.0005094}, lti::Polynomial{0.0004542, 0.01264, 1.0, 0.0}}};
}

}  // namespace loopsmith::bench
