#include "loopsmith/runtime/udp_packet.hpp"

#include <array>
#include <cstring>

namespace loopsmith::runtime {

namespace {

constexpr std::array<std::uint32_t, 256> make_table() {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[i] = c;
  }
  return t;
}
constexpr auto kTable = make_table();

// Little-endian fields, whatever the host.
void put16(std::uint8_t* p, std::uint16_t v) noexcept {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
void put32(std::uint8_t* p, std::uint32_t v) noexcept {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void put64(std::uint8_t* p, std::uint64_t v) noexcept {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
std::uint16_t get16(const std::uint8_t* p) noexcept { return static_cast<std::uint16_t>(p[0] | (p[1] << 8)); }
std::uint32_t get32(const std::uint8_t* p) noexcept {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}
std::uint64_t get64(const std::uint8_t* p) noexcept {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}
void put_double(std::uint8_t* p, double d) noexcept {
  std::uint64_t v = 0;
  std::memcpy(&v, &d, 8);
  put64(p, v);
}
double get_double(const std::uint8_t* p) noexcept {
  const std::uint64_t v = get64(p);
  double d = 0.0;
  std::memcpy(&d, &v, 8);
  return d;
}

}  // namespace

std::uint32_t crc32(const std::uint8_t* data, std::size_t n) noexcept {
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i) c = kTable[(c ^ data[i]) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

void encode(const SensorPacket& p, std::uint8_t out[kSensorPacketSize]) noexcept {
  std::memcpy(out, "LSMS", 4);
  put16(out + 4, kPacketVersion);
  put16(out + 6, p.epoch);
  put32(out + 8, p.sequence);
  put64(out + 12, p.time_ns);
  put_double(out + 20, p.position_rad);
  put32(out + 28, crc32(out, 28));
}

void encode(const CommandPacket& p, std::uint8_t out[kCommandPacketSize]) noexcept {
  std::memcpy(out, "LSCM", 4);
  put16(out + 4, kPacketVersion);
  put16(out + 6, p.status);
  put32(out + 8, p.sequence);
  put_double(out + 12, p.command_counts);
  put32(out + 20, crc32(out, 20));
}

PacketError decode(const std::uint8_t* d, std::size_t n, SensorPacket* out) noexcept {
  if (n != kSensorPacketSize) return PacketError::kSize;
  if (std::memcmp(d, "LSMS", 4) != 0) return PacketError::kMagic;
  if (get16(d + 4) != kPacketVersion) return PacketError::kVersion;
  if (get32(d + 28) != crc32(d, 28)) return PacketError::kChecksum;
  out->epoch = get16(d + 6);
  out->sequence = get32(d + 8);
  out->time_ns = get64(d + 12);
  out->position_rad = get_double(d + 20);
  return PacketError::kNone;
}

PacketError decode(const std::uint8_t* d, std::size_t n, CommandPacket* out) noexcept {
  if (n != kCommandPacketSize) return PacketError::kSize;
  if (std::memcmp(d, "LSCM", 4) != 0) return PacketError::kMagic;
  if (get16(d + 4) != kPacketVersion) return PacketError::kVersion;
  if (get32(d + 20) != crc32(d, 20)) return PacketError::kChecksum;
  out->status = get16(d + 6);
  out->sequence = get32(d + 8);
  out->command_counts = get_double(d + 12);
  return PacketError::kNone;
}

std::uint16_t packet_version(const std::uint8_t* d, std::size_t n) noexcept { return n >= 6 ? get16(d + 4) : 0; }

std::size_t encode(const ArmSensorPacket& p, std::uint8_t* out) noexcept {
  const std::size_t n = p.n_joints;
  if (n < 1 || n > kMaxJoints) return 0;
  std::memcpy(out, "LSMS", 4);
  put16(out + 4, kArmPacketVersion);
  put16(out + 6, p.epoch);
  put32(out + 8, p.sequence);
  put64(out + 12, p.time_ns);
  put16(out + 20, static_cast<std::uint16_t>(n));
  put16(out + 22, p.has_wrench ? kFlagBaseWrench : 0);
  std::uint8_t* q = out + 24;
  for (std::size_t i = 0; i < n; ++i, q += 8) put_double(q, p.position[i]);
  if (p.has_wrench) {
    for (std::size_t i = 0; i < 3; ++i, q += 8) put_double(q, p.force_n[i]);
    for (std::size_t i = 0; i < 3; ++i, q += 8) put_double(q, p.moment_nm[i]);
  }
  const auto body = static_cast<std::size_t>(q - out);
  put32(q, crc32(out, body));
  return body + 4;
}

std::size_t encode(const ArmCommandPacket& p, std::uint8_t* out) noexcept {
  const std::size_t n = p.n_joints;
  if (n < 1 || n > kMaxJoints) return 0;
  std::memcpy(out, "LSCM", 4);
  put16(out + 4, kArmPacketVersion);
  put16(out + 6, static_cast<std::uint16_t>(n));
  put32(out + 8, p.sequence);
  std::uint8_t* q = out + 12;
  for (std::size_t i = 0; i < n; ++i, q += 8) put_double(q, p.command_counts[i]);
  for (std::size_t i = 0; i < n; ++i, q += 2) put16(q, p.status[i]);
  const auto body = static_cast<std::size_t>(q - out);
  put32(q, crc32(out, body));
  return body + 4;
}

PacketError decode(const std::uint8_t* d, std::size_t size, ArmSensorPacket* out) noexcept {
  if (size < 28) return PacketError::kSize;
  if (std::memcmp(d, "LSMS", 4) != 0) return PacketError::kMagic;
  if (get16(d + 4) != kArmPacketVersion) return PacketError::kVersion;
  const std::size_t n = get16(d + 20);
  const std::uint16_t flags = get16(d + 22);
  if (n < 1 || n > kMaxJoints) return PacketError::kJoints;
  if ((flags & ~kFlagBaseWrench) != 0) return PacketError::kFlags;
  const bool wrench = (flags & kFlagBaseWrench) != 0;
  if (size != arm_sensor_packet_size(n, wrench)) return PacketError::kSize;
  if (get32(d + size - 4) != crc32(d, size - 4)) return PacketError::kChecksum;
  out->epoch = get16(d + 6);
  out->sequence = get32(d + 8);
  out->time_ns = get64(d + 12);
  out->n_joints = static_cast<std::uint16_t>(n);
  out->has_wrench = wrench;
  const std::uint8_t* q = d + 24;
  for (std::size_t i = 0; i < n; ++i, q += 8) out->position[i] = get_double(q);
  if (wrench) {
    for (std::size_t i = 0; i < 3; ++i, q += 8) out->force_n[i] = get_double(q);
    for (std::size_t i = 0; i < 3; ++i, q += 8) out->moment_nm[i] = get_double(q);
  }
  return PacketError::kNone;
}

PacketError decode(const std::uint8_t* d, std::size_t size, ArmCommandPacket* out) noexcept {
  if (size < 16) return PacketError::kSize;
  if (std::memcmp(d, "LSCM", 4) != 0) return PacketError::kMagic;
  if (get16(d + 4) != kArmPacketVersion) return PacketError::kVersion;
  const std::size_t n = get16(d + 6);
  if (n < 1 || n > kMaxJoints) return PacketError::kJoints;
  if (size != arm_command_packet_size(n)) return PacketError::kSize;
  if (get32(d + size - 4) != crc32(d, size - 4)) return PacketError::kChecksum;
  out->n_joints = static_cast<std::uint16_t>(n);
  out->sequence = get32(d + 8);
  const std::uint8_t* q = d + 12;
  for (std::size_t i = 0; i < n; ++i, q += 8) out->command_counts[i] = get_double(q);
  for (std::size_t i = 0; i < n; ++i, q += 2) out->status[i] = get16(q);
  return PacketError::kNone;
}

}  // namespace loopsmith::runtime
