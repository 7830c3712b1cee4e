// The `udp` backend: sensor datagrams in, command datagrams out, to an external I/O process
// (udp_packet.hpp): version 2 packets carry every joint of the arm and the base wrench; an arm of
// one joint without a base sensor also takes version 1 (the single-joint packet), and answers
// each packet in its version. Each period read() drains the socket without blocking and keeps the newest
// valid sensor packet; it counts and rejects malformed ones (wrong size, magic, version,
// checksum), packets of another arm's shape (another number of joints, a wrench where the arm
// has no base-sensor joints or none where it has), duplicates and late ones (a sequence at or below the last accepted), and counts
// the sequence gaps as lost. When no valid packet has come for watchdog_periods periods, the
// joint is starved: the executive commands the safe output (0) until packets return.
// Restarts: a packet of a new epoch (SensorPacket::epoch) is the I/O process started again; it
// is followed from that packet on (its sequence numbers start afresh) and counted as a restart.
// A packet of an epoch already left (an old stream's packet replayed or delayed) is refused and
// counted as stale: only a new stream re-arms the servo, never an old one. The epochs left are
// remembered (the last 64); a sender that keeps epoch 0 gets no restart detection.
// The socket is made in the constructor; read() and write() never allocate or block.
#pragma once

#include <netinet/in.h>

#include <cstdint>
#include <string>

#include "loopsmith/runtime/executive.hpp"
#include "loopsmith/runtime/udp_packet.hpp"

namespace loopsmith::runtime {

struct UdpCounters {
  long valid = 0;
  long malformed = 0;  ///< wrong size, magic, version or checksum
  long mismatched = 0; ///< another number of joints, or a base wrench where none belongs (or none where one does)
  long duplicate = 0;
  long late = 0;
  long lost = 0;       ///< sequence numbers skipped
  long restarts = 0;   ///< new epochs followed
  long stale = 0;      ///< packets of an epoch already left
  long starved_periods = 0;
  long commands_sent = 0;
};

class UdpIo final : public ArmIo {
 public:
  /// bind "ADDR:PORT" (port 0: any free one); peer "" answers whoever sent the last valid
  /// packet; n_joints: the arm's (1..16); base_wrench: whether its packets carry the base
  /// sensor's wrench. Throws SetupError when the socket cannot be made (before the loop).
  UdpIo(const std::string& bind, const std::string& peer, int watchdog_periods, std::size_t n_joints = 1,
        bool base_wrench = false);
  ~UdpIo() override;
  UdpIo(const UdpIo&) = delete;
  UdpIo& operator=(const UdpIo&) = delete;

  void read(ArmReading& reading) noexcept override;
  void write(const std::array<double, kMaxJoints>& command_counts) noexcept override;
  bool starved() const noexcept override { return periods_without_packet_ >= watchdog_; }
  void report_status(const std::array<std::uint8_t, kMaxJoints>& status) noexcept override { status_ = status; }

  const UdpCounters& counters() const noexcept { return c_; }
  int port() const noexcept;  ///< the bound port

 private:
  int fd_ = -1;
  sockaddr_in peer_{};
  bool have_peer_ = false;
  bool fixed_peer_ = false;
  int watchdog_ = 3;
  int periods_without_packet_ = 1 << 20;  // starved until the first packet
  bool have_seq_ = false;
  std::uint32_t last_seq_ = 0;
  std::uint16_t epoch_ = 0;
  std::uint16_t left_[64] = {};  // epochs left, a ring
  int left_count_ = 0;
  std::size_t n_ = 1;
  bool wrench_ = false;
  std::uint16_t answer_version_ = kArmPacketVersion;  // the version of the last packet accepted
  std::array<double, kMaxJoints> position_{};
  Wrench base_;
  std::array<std::uint8_t, kMaxJoints> status_{};
  UdpCounters c_;
};

/// "127.0.0.1:49152" -> sockaddr_in; false when it is not an IPv4 address and port.
bool parse_endpoint(const std::string& s, sockaddr_in* out) noexcept;

}  // namespace loopsmith::runtime
