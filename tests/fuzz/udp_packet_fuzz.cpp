// The UDP packet parsers (both kinds, both versions), which must never throw nor read past the
// datagram; a version-2 packet that decodes encodes back to the same bytes.
#include "fuzz_target.hpp"
#include "loopsmith/error.hpp"
#include "loopsmith/runtime/udp_packet.hpp"

#include <cstring>

LOOPSMITH_FUZZ_TARGET({
  loopsmith::runtime::SensorPacket s;
  loopsmith::runtime::CommandPacket c;
  loopsmith::runtime::decode(data, size, &s);
  loopsmith::runtime::decode(data, size, &c);
  loopsmith::runtime::ArmSensorPacket as;
  loopsmith::runtime::ArmCommandPacket ac;
  std::uint8_t back[loopsmith::runtime::kMaxArmPacketSize];
  if (loopsmith::runtime::decode(data, size, &as) == loopsmith::runtime::PacketError::kNone) {
    if (loopsmith::runtime::encode(as, back) != size || std::memcmp(back, data, size) != 0) __builtin_trap();
  }
  if (loopsmith::runtime::decode(data, size, &ac) == loopsmith::runtime::PacketError::kNone) {
    if (loopsmith::runtime::encode(ac, back) != size || std::memcmp(back, data, size) != 0) __builtin_trap();
  }
  (void)loopsmith::runtime::packet_version(data, size);
})
