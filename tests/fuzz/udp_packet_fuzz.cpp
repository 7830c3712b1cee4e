// The UDP packet parser (both packet kinds), which must never throw.
#include "fuzz_target.hpp"
#include "loopsmith/error.hpp"
#include "loopsmith/runtime/udp_packet.hpp"

LOOPSMITH_FUZZ_TARGET({
  loopsmith::runtime::SensorPacket s;
  loopsmith::runtime::CommandPacket c;
  loopsmith::runtime::decode(data, size, &s);
  loopsmith::runtime::decode(data, size, &c);
})
