// The runtime's one error type. The runtime includes nothing of core, so it cannot throw
// loopsmith::Error; and it throws only while it is set up, before the loop starts (a socket that
// cannot be bound, an endpoint that is not an address): inside the loop, step() returns a status
// and never throws.
#pragma once

#include <stdexcept>

namespace loopsmith::runtime {

/// A runtime part that cannot be set up as asked. what() names the setting and the reason.
class SetupError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace loopsmith::runtime
