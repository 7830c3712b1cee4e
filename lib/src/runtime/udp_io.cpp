#include "loopsmith/runtime/udp_io.hpp"

#include "loopsmith/runtime/error.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <string>

namespace loopsmith::runtime {

bool parse_endpoint(const std::string& s, sockaddr_in* out) noexcept {
  const auto colon = s.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 >= s.size()) return false;
  const std::string host = s.substr(0, colon);
  const std::string port = s.substr(colon + 1);
  char* end = nullptr;
  const long p = std::strtol(port.c_str(), &end, 10);
  if (*end != '\0' || p < 0 || p > 65535) return false;
  std::memset(out, 0, sizeof *out);
  out->sin_family = AF_INET;
  out->sin_port = htons(static_cast<std::uint16_t>(p));
  return inet_pton(AF_INET, host.c_str(), &out->sin_addr) == 1;
}

UdpIo::UdpIo(const std::string& bind_to, const std::string& peer, int watchdog_periods, std::size_t n_joints, bool wrench)
    : watchdog_(watchdog_periods), n_(n_joints), wrench_(wrench) {
  if (n_ < 1 || n_ > kMaxJoints) throw SetupError("`UdpIo::joints` " + std::to_string(n_) + ": 1 to 16");
  // Until a packet says otherwise, a fixed peer is answered as the arm's shape suggests: a
  // single joint without a base sensor in version 1, as before version 2 existed.
  answer_version_ = n_ == 1 && !wrench_ ? kPacketVersion : kArmPacketVersion;
  sockaddr_in addr{};
  if (!parse_endpoint(bind_to, &addr)) throw SetupError("`UdpIo::bind` " + bind_to + ": not an IPv4 ADDR:PORT");
  if (!peer.empty()) {
    if (!parse_endpoint(peer, &peer_)) throw SetupError("`UdpIo::peer` " + peer + ": not an IPv4 ADDR:PORT");
    have_peer_ = fixed_peer_ = true;
  }
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK, 0);
  if (fd_ < 0) throw SetupError(std::string("socket: ") + std::strerror(errno));
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    const int e = errno;
    ::close(fd_);
    throw SetupError("`UdpIo::bind` " + bind_to + ": " + std::strerror(e));
  }
}

UdpIo::~UdpIo() {
  if (fd_ >= 0) ::close(fd_);
}

int UdpIo::port() const noexcept {
  sockaddr_in a{};
  socklen_t n = sizeof a;
  if (::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &n) != 0) return -1;
  return ntohs(a.sin_port);
}

void UdpIo::read(ArmReading& reading) noexcept {
  std::uint8_t buf[512];
  bool fresh = false;
  for (int i = 0; i < 64; ++i) {  // bounded: a flood cannot hold the loop
    sockaddr_in from{};
    socklen_t fl = sizeof from;
    const ssize_t n = ::recvfrom(fd_, buf, sizeof buf, MSG_TRUNC, reinterpret_cast<sockaddr*>(&from), &fl);
    if (n < 0) break;  // EAGAIN: drained
    // Either version, read into one form; an oversize datagram reports its full size (MSG_TRUNC)
    // and fails its size check.
    ArmSensorPacket p;
    const auto size = static_cast<std::size_t>(n);
    const std::uint16_t version = size <= sizeof buf ? packet_version(buf, size) : 0;
    if (version == kPacketVersion) {
      SensorPacket v1;
      if (decode(buf, size, &v1) != PacketError::kNone) {
        ++c_.malformed;
        continue;
      }
      p.sequence = v1.sequence;
      p.time_ns = v1.time_ns;
      p.epoch = v1.epoch;
      p.n_joints = 1;
      p.position[0] = v1.position_rad;
    } else if (size > sizeof buf || decode(buf, size, &p) != PacketError::kNone) {
      ++c_.malformed;
      continue;
    }
    if (p.n_joints != n_ || p.has_wrench != wrench_) {
      ++c_.mismatched;  // another arm's packet: its positions are not this arm's joints
      continue;
    }
    if (have_seq_ && p.epoch != epoch_) {
      bool left = false;
      for (int k = 0; k < std::min(left_count_, 64); ++k) left = left || left_[k] == p.epoch;
      if (left) {
        ++c_.stale;  // an old stream's packet: never re-arms
        continue;
      }
      left_[left_count_++ % 64] = epoch_;  // the I/O process restarted: follow its new stream
      have_seq_ = false;
      ++c_.restarts;
    }
    if (have_seq_) {
      const std::int32_t d = static_cast<std::int32_t>(p.sequence - last_seq_);
      if (d == 0) {
        ++c_.duplicate;
        continue;
      }
      if (d < 0) {
        ++c_.late;
        continue;
      }
      c_.lost += d - 1;
    }
    have_seq_ = true;
    epoch_ = p.epoch;
    last_seq_ = p.sequence;
    position_ = p.position;
    base_.force = Eigen::Vector3d(p.force_n[0], p.force_n[1], p.force_n[2]);
    base_.moment = Eigen::Vector3d(p.moment_nm[0], p.moment_nm[1], p.moment_nm[2]);
    answer_version_ = version == kPacketVersion ? kPacketVersion : kArmPacketVersion;
    fresh = true;
    ++c_.valid;
    if (!fixed_peer_) {
      peer_ = from;
      have_peer_ = true;
    }
  }
  periods_without_packet_ = fresh ? 0 : periods_without_packet_ + 1;
  if (starved()) ++c_.starved_periods;
  reading.position = position_;
  reading.base = base_;
}

void UdpIo::write(const std::array<double, kMaxJoints>& command) noexcept {
  if (!have_peer_) return;
  std::uint8_t buf[kMaxArmPacketSize];
  std::size_t size = 0;
  if (answer_version_ == kPacketVersion) {
    encode(CommandPacket{last_seq_, status_[0], command[0]}, buf);
    size = kCommandPacketSize;
  } else {
    ArmCommandPacket c;
    c.sequence = last_seq_;
    c.n_joints = static_cast<std::uint16_t>(n_);
    c.command_counts = command;
    for (std::size_t i = 0; i < n_; ++i) c.status[i] = status_[i];
    size = encode(c, buf);
  }
  if (::sendto(fd_, buf, size, 0, reinterpret_cast<const sockaddr*>(&peer_), sizeof peer_) == static_cast<ssize_t>(size))
    ++c_.commands_sent;
}

}  // namespace loopsmith::runtime
