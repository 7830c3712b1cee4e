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

UdpIo::UdpIo(const std::string& bind_to, const std::string& peer, int watchdog_periods) : watchdog_(watchdog_periods) {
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

double UdpIo::read() noexcept {
  std::uint8_t buf[512];
  bool fresh = false;
  for (int i = 0; i < 64; ++i) {  // bounded: a flood cannot hold the loop
    sockaddr_in from{};
    socklen_t fl = sizeof from;
    const ssize_t n = ::recvfrom(fd_, buf, sizeof buf, MSG_TRUNC, reinterpret_cast<sockaddr*>(&from), &fl);
    if (n < 0) break;  // EAGAIN: drained
    SensorPacket p;
    if (decode(buf, static_cast<std::size_t>(n), &p) != PacketError::kNone) {
      ++c_.malformed;  // an oversize datagram reports its full size (MSG_TRUNC) and lands here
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
    position_ = p.position_rad;
    fresh = true;
    ++c_.valid;
    if (!fixed_peer_) {
      peer_ = from;
      have_peer_ = true;
    }
  }
  periods_without_packet_ = fresh ? 0 : periods_without_packet_ + 1;
  if (starved()) ++c_.starved_periods;
  return position_;
}

void UdpIo::write(double command) noexcept {
  if (!have_peer_) return;
  std::uint8_t buf[kCommandPacketSize];
  encode(CommandPacket{last_seq_, status_, command}, buf);
  if (::sendto(fd_, buf, sizeof buf, 0, reinterpret_cast<const sockaddr*>(&peer_), sizeof peer_) ==
      static_cast<ssize_t>(sizeof buf))
    ++c_.commands_sent;
}

}  // namespace loopsmith::runtime
