// Fault injection through the udp backend with a test peer on loopback: NaN and out-of-range
// values, dropouts, late and duplicated packets, garbage bytes, oversize datagrams. The safe
// output within one period, every fault counted, the process alive.
#include "loopsmith/runtime/udp_io.hpp"

#include <arpa/inet.h>
#include <sys/socket.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <cstring>
#include <thread>
#include <vector>

#include "loopsmith/runtime/servo_comp.hpp"

using namespace loopsmith::runtime;
using namespace std::chrono_literals;

TEST_CASE("udp packets: round trip, and every kind of damage is caught") {
  std::uint8_t b[kSensorPacketSize];
  encode(SensorPacket{7, 123456789ULL, 0.25}, b);
  SensorPacket p;
  REQUIRE(decode(b, sizeof b, &p) == PacketError::kNone);
  CHECK(p.sequence == 7);
  CHECK(p.time_ns == 123456789ULL);
  CHECK(p.position_rad == 0.25);
  CHECK(decode(b, sizeof b - 1, &p) == PacketError::kSize);
  for (std::size_t i = 0; i < sizeof b; ++i) {
    std::uint8_t c[kSensorPacketSize];
    std::memcpy(c, b, sizeof c);
    c[i] ^= 0x10;  // any single flipped bit is rejected
    CHECK(decode(c, sizeof c, &p) != PacketError::kNone);
  }
  std::uint8_t m[kCommandPacketSize];
  encode(CommandPacket{9, 2, -12.5}, m);
  CommandPacket q;
  REQUIRE(decode(m, sizeof m, &q) == PacketError::kNone);
  CHECK(q.command_counts == -12.5);
  CHECK(q.status == 2);
  // The standard CRC-32 check value.
  const char* check = "123456789";
  CHECK(crc32(reinterpret_cast<const std::uint8_t*>(check), 9) == 0xCBF43926u);
}

TEST_CASE("udp backend: fault injection from a loopback peer") {
  ServoCompConfig cfg;
  cfg.sample_time_s = 0.005;
  cfg.n_sections = 1;
  cfg.sections[0] = {1000.0, 0.0, 0.0, 0.0, 0.0};  // a proportional gain of 1000 counts/rad
  cfg.output_limit_counts = 2047.0;
  UdpIo io("127.0.0.1:0", "", 10);
  const int port = io.port();
  REQUIRE(port > 0);

  // The peer.
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  REQUIRE(fd >= 0);
  sockaddr_in me{};
  me.sin_family = AF_INET;
  me.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  REQUIRE(::bind(fd, reinterpret_cast<sockaddr*>(&me), sizeof me) == 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(static_cast<std::uint16_t>(port));
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  auto send_raw = [&](const void* d, std::size_t n) { ::sendto(fd, d, n, 0, reinterpret_cast<sockaddr*>(&to), sizeof to); };
  std::uint32_t seq = 0;
  auto send_pos = [&](double pos, std::uint32_t s) {
    std::uint8_t b[kSensorPacketSize];
    encode(SensorPacket{s, 0, pos}, b);
    send_raw(b, sizeof b);
  };

  Trajectory tr;  // reference 0.01 rad: command 10 counts while the position reads 0
  tr.amplitude_rad = 0.01;
  ArmLoop arm;
  JointLoopConfig lc;
  lc.range = {-1.0, 1.0};
  arm.add_servo(cfg, lc, tr);
  Executive ex({0.005, 100000, false});  // stopped by the test, not by the count
  std::atomic<bool> stop{false};
  LoopStats st;
  std::thread loop([&] { st = ex.run(arm, io, nullptr, nullptr, stop); });

  std::vector<CommandPacket> got;
  auto drain = [&] {
    std::uint8_t b[64];
    for (;;) {
      const ssize_t n = ::recv(fd, b, sizeof b, MSG_DONTWAIT);  // never wait: the peer must keep sending
      if (n <= 0) break;
      CommandPacket c;
      if (decode(b, static_cast<std::size_t>(n), &c) == PacketError::kNone) got.push_back(c);
    }
  };
  // Healthy traffic, with damage mixed in.
  for (int k = 0; k < 60; ++k) {
    send_pos(0.0, ++seq);
    if (k == 10) send_raw("garbage!", 8);
    if (k == 12) {
      std::vector<std::uint8_t> big(4000, 0xAB);
      send_raw(big.data(), big.size());  // oversize
    }
    if (k == 14) {
      std::uint8_t b[kSensorPacketSize];
      encode(SensorPacket{seq, 0, 0.0}, b);
      b[25] ^= 1;  // bad checksum
      send_raw(b, sizeof b);
    }
    if (k == 16) send_pos(0.0, seq);      // duplicate
    if (k == 18) send_pos(0.0, seq - 5);  // late
    if (k == 20) seq += 3;                // three lost
    std::this_thread::sleep_for(5ms);
    drain();
  }
  const std::size_t before_dropout = got.size();
  REQUIRE(before_dropout > 10);
  CHECK(got.back().command_counts == Approx(10.0));  // healthy: 1000 x 0.01
  // A dropout: the watchdog commands 0 after 10 periods (50 ms) without a packet.
  std::this_thread::sleep_for(300ms);
  drain();
  CHECK(got.back().command_counts == 0.0);
  const std::size_t after_dropout = got.size();
  // Traffic back: commands resume.
  for (int k = 0; k < 20; ++k) {
    send_pos(0.0, ++seq);
    std::this_thread::sleep_for(5ms);
    drain();
  }
  CHECK(got.back().command_counts == Approx(10.0));
  // A NaN measurement: the safe output at once, latched even when good packets follow.
  const std::uint32_t nan_seq = ++seq;
  send_pos(std::nan(""), nan_seq);
  std::this_thread::sleep_for(15ms);
  for (int k = 0; k < 10; ++k) {
    send_pos(0.0, ++seq);
    std::this_thread::sleep_for(5ms);
    drain();
  }
  CHECK(got.back().command_counts == 0.0);
  CHECK(got.back().status == static_cast<std::uint16_t>(ServoStatus::kFault));
  CHECK(arm.servo(0).fault() == ServoFault::kNonFiniteMeasurement);
  // Within one period: the very command that answers the NaN packet is the safe one.
  bool answered = false;
  for (const auto& g : got)
    if (g.sequence == nan_seq && !answered) {
      answered = true;
      CHECK(g.command_counts == 0.0);
      CHECK(g.status == static_cast<std::uint16_t>(ServoStatus::kFault));
    }
  CHECK(answered);
  stop.store(true);
  loop.join();
  ::close(fd);

  const auto& c = io.counters();
  INFO("valid " << c.valid << " malformed " << c.malformed << " dup " << c.duplicate << " late " << c.late << " lost "
                << c.lost << " starved " << c.starved_periods << " sent " << c.commands_sent << " periods " << st.periods
                << " overruns " << st.overruns << " got " << got.size());
  CHECK(c.malformed == 3);  // garbage, oversize, bad checksum
  CHECK(c.duplicate == 1);
  CHECK(c.late == 1);
  CHECK(c.lost == 3);
  CHECK(c.starved_periods >= 20);
  CHECK(st.starved >= 20);
  CHECK(st.faults >= 1);
  CHECK(after_dropout > before_dropout);
}

TEST_CASE("udp backend: an out-of-range measurement gets the safe output in the period it arrives") {
  ServoCompConfig cfg;
  cfg.sample_time_s = 0.005;
  cfg.n_sections = 1;
  cfg.sections[0] = {1000.0, 0.0, 0.0, 0.0, 0.0};
  UdpIo io("127.0.0.1:0", "", 10);
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in me{};
  me.sin_family = AF_INET;
  me.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  REQUIRE(::bind(fd, reinterpret_cast<sockaddr*>(&me), sizeof me) == 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(static_cast<std::uint16_t>(io.port()));
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  Trajectory tr;
  tr.amplitude_rad = 0.01;
  ArmLoop arm;
  JointLoopConfig lc;
  lc.range = {-1.0, 1.0};
  arm.add_servo(cfg, lc, tr);
  Executive ex({0.005, 100000, false});
  std::atomic<bool> stop{false};
  std::thread loop([&] { ex.run(arm, io, nullptr, nullptr, stop); });
  std::vector<CommandPacket> got;
  for (std::uint32_t s = 1; s <= 40; ++s) {
    std::uint8_t b[kSensorPacketSize];
    encode(SensorPacket{s, 0, s == 30 ? 2.0 : 0.0}, b);  // packet 30 reads 2 rad: out of range
    ::sendto(fd, b, sizeof b, 0, reinterpret_cast<sockaddr*>(&to), sizeof to);
    std::this_thread::sleep_for(5ms);
    std::uint8_t in[64];
    for (ssize_t n; (n = ::recv(fd, in, sizeof in, MSG_DONTWAIT)) > 0;) {
      CommandPacket c;
      if (decode(in, static_cast<std::size_t>(n), &c) == PacketError::kNone) got.push_back(c);
    }
  }
  stop.store(true);
  loop.join();
  ::close(fd);
  CHECK(arm.servo(0).fault() == ServoFault::kMeasurementOutOfRange);
  bool before = false, at = false;
  for (const auto& c : got) {
    if (c.sequence == 29 && c.command_counts == Approx(10.0)) before = true;
    if (c.sequence == 30) {
      at = true;
      CHECK(c.command_counts == 0.0);
    }
  }
  CHECK(before);
  CHECK(at);
  CHECK_THROWS(UdpIo("not-an-address", "", 3));
}

TEST_CASE("udp backend: an I/O process restart is followed, an old stream's packet never re-arms") {
  // The issue: after the I/O process restarted (sequences from 1 again), every packet counted as
  // late and the servo stayed in its safe state for ever.
  UdpIo udp("127.0.0.1:0", "", 3);
  struct OneJoint {  // the arm's read as a single joint's
    UdpIo& u;
    double read() {
      ArmReading r;
      u.read(r);
      return r.position[0];
    }
    bool starved() const { return u.starved(); }
    const UdpCounters& counters() const { return u.counters(); }
    int port() const { return u.port(); }
  } io{udp};
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  REQUIRE(fd >= 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(static_cast<std::uint16_t>(io.port()));
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  auto send = [&](std::uint16_t epoch, std::uint32_t seq, double pos) {
    std::uint8_t b[kSensorPacketSize];
    encode(SensorPacket{seq, 0, pos, epoch}, b);
    ::sendto(fd, b, sizeof b, 0, reinterpret_cast<sockaddr*>(&to), sizeof to);
    std::this_thread::sleep_for(2ms);  // loopback delivery before the read
  };
  // The first stream runs to sequence 500, then goes silent: starved.
  send(0x1234, 500, 0.1);
  CHECK(io.read() == 0.1);
  CHECK_FALSE(io.starved());
  for (int k = 0; k < 3; ++k) io.read();
  CHECK(io.starved());
  // The I/O process restarts with a new epoch and sequence 1: followed at once, re-armed.
  send(0x5a5a, 1, 0.2);
  CHECK(io.read() == 0.2);
  CHECK_FALSE(io.starved());
  send(0x5a5a, 2, 0.3);
  CHECK(io.read() == 0.3);
  CHECK(io.counters().restarts == 1);
  CHECK(io.counters().late == 0);
  // A replayed packet of the old stream (even with a higher sequence) is stale, never followed.
  for (int k = 0; k < 4; ++k) io.read();
  REQUIRE(io.starved());
  send(0x1234, 501, 9.9);
  CHECK(io.read() == 0.3);
  CHECK(io.starved());
  CHECK(io.counters().stale == 1);
  CHECK(io.counters().restarts == 1);
  // Within a stream, a lower sequence is still late.
  send(0x5a5a, 3, 0.4);
  CHECK(io.read() == 0.4);
  send(0x5a5a, 2, 0.5);
  CHECK(io.read() == 0.4);
  CHECK(io.counters().late == 1);
  ::close(fd);
}
