// The UDP packets between servo-run and an external I/O process (loopsmith-files(5)): fixed
// size, little-endian, versioned, sequence-numbered, CRC-32 protected. Encoding and decoding
// never allocate; a datagram that is not exactly a valid packet is rejected with a reason.
//
//   sensor  (I/O process -> servo-run), 32 bytes:
//     0 magic "LSMS" | 4 u16 version = 1 | 6 u16 epoch | 8 u32 sequence | 12 u64 time_ns
//     20 f64 position_rad | 28 u32 crc32 of bytes 0..27
//   command (servo-run -> I/O process), 24 bytes:
//     0 magic "LSCM" | 4 u16 version = 1 | 6 u16 status | 8 u32 sequence (of the sensor
//     packet answered) | 12 f64 command_counts | 20 u32 crc32 of bytes 0..19
#pragma once

#include <cstddef>
#include <cstdint>

namespace loopsmith::runtime {

inline constexpr std::uint16_t kPacketVersion = 1;
inline constexpr std::size_t kSensorPacketSize = 32;
inline constexpr std::size_t kCommandPacketSize = 24;

struct SensorPacket {
  std::uint32_t sequence = 0;
  std::uint64_t time_ns = 0;
  double position_rad = 0.0;
  /// The I/O process's stream: a value it draws anew each time it starts (nonzero, random), so
  /// that its restart (sequence numbers from 1 again) is told from late packets, and an old
  /// stream's packet replayed is told from a restart (udp_io.hpp). 0: a sender without epochs.
  std::uint16_t epoch = 0;
};

struct CommandPacket {
  std::uint32_t sequence = 0;
  std::uint16_t status = 0;
  double command_counts = 0.0;
};

enum class PacketError : std::uint8_t { kNone, kSize, kMagic, kVersion, kChecksum };

std::uint32_t crc32(const std::uint8_t* data, std::size_t n) noexcept;

void encode(const SensorPacket& p, std::uint8_t out[kSensorPacketSize]) noexcept;
void encode(const CommandPacket& p, std::uint8_t out[kCommandPacketSize]) noexcept;
PacketError decode(const std::uint8_t* data, std::size_t n, SensorPacket* out) noexcept;
PacketError decode(const std::uint8_t* data, std::size_t n, CommandPacket* out) noexcept;

}  // namespace loopsmith::runtime
