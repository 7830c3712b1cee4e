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
//
// Version 2 carries a whole arm (every joint of the loop and the base sensor's wrench):
//   sensor, 28 + 8 n (+ 48 with the wrench) bytes:
//     0 magic "LSMS" | 4 u16 version = 2 | 6 u16 epoch | 8 u32 sequence | 12 u64 time_ns
//     20 u16 n (joints, 1..16) | 22 u16 flags (bit 0: the base wrench follows the positions; no
//     other bit may be set) | 24 f64 position[n] (rad, or the resolver's count for a joint whose
//     gain file has resolver_bits) | then, with bit 0, f64 force_n[3], moment_nm[3] (x, y, z)
//     | u32 crc32 of every byte before it
//   command, 16 + 10 n bytes:
//     0 magic "LSCM" | 4 u16 version = 2 | 6 u16 n | 8 u32 sequence (of the sensor packet
//     answered) | 12 f64 command_counts[n] | 12 + 8 n u16 status[n] | u32 crc32 of every byte before it
// A datagram's size must be exactly its n's (and flag's); servo-run answers a packet in its version.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "loopsmith/runtime/servo_config.hpp"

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

enum class PacketError : std::uint8_t { kNone, kSize, kMagic, kVersion, kChecksum, kJoints, kFlags };

inline constexpr std::uint16_t kArmPacketVersion = 2;
inline constexpr std::uint16_t kFlagBaseWrench = 1;
inline constexpr std::size_t arm_sensor_packet_size(std::size_t n, bool wrench) { return 28 + 8 * n + (wrench ? 48 : 0); }
inline constexpr std::size_t arm_command_packet_size(std::size_t n) { return 16 + 10 * n; }
inline constexpr std::size_t kMaxArmPacketSize = arm_sensor_packet_size(kMaxJoints, true);

struct ArmSensorPacket {
  std::uint32_t sequence = 0;
  std::uint64_t time_ns = 0;
  std::uint16_t epoch = 0;  ///< as SensorPacket::epoch
  std::uint16_t n_joints = 1;
  std::array<double, kMaxJoints> position{};  ///< Unit: [rad] or [counts]
  bool has_wrench = false;
  std::array<double, 3> force_n{}, moment_nm{};  ///< Unit: [N], [Nm]
};

struct ArmCommandPacket {
  std::uint32_t sequence = 0;
  std::uint16_t n_joints = 1;
  std::array<double, kMaxJoints> command_counts{};
  std::array<std::uint16_t, kMaxJoints> status{};
};

std::uint32_t crc32(const std::uint8_t* data, std::size_t n) noexcept;

void encode(const SensorPacket& p, std::uint8_t out[kSensorPacketSize]) noexcept;
void encode(const CommandPacket& p, std::uint8_t out[kCommandPacketSize]) noexcept;
PacketError decode(const std::uint8_t* data, std::size_t n, SensorPacket* out) noexcept;
PacketError decode(const std::uint8_t* data, std::size_t n, CommandPacket* out) noexcept;

/// Version 2: the bytes written (out holds at least kMaxArmPacketSize); 0 when n_joints is not 1..16.
std::size_t encode(const ArmSensorPacket& p, std::uint8_t* out) noexcept;
std::size_t encode(const ArmCommandPacket& p, std::uint8_t* out) noexcept;
PacketError decode(const std::uint8_t* data, std::size_t n, ArmSensorPacket* out) noexcept;
PacketError decode(const std::uint8_t* data, std::size_t n, ArmCommandPacket* out) noexcept;
/// The version field of a datagram that starts with a magic (0 when it is too short).
std::uint16_t packet_version(const std::uint8_t* data, std::size_t n) noexcept;

}  // namespace loopsmith::runtime
