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
#include <tuple>
#include <vector>

#include "loopsmith/runtime/servo_comp.hpp"

using namespace loopsmith::runtime;
using namespace std::chrono_literals;

namespace {
// A peer on loopback: sends to the backend's port, takes its answers without waiting.
struct TestPeer {
  int fd = -1;
  sockaddr_in to{};
  explicit TestPeer(int port) {
    fd = ::socket(AF_INET, SOCK_DGRAM, 0);
    REQUIRE(fd >= 0);
    sockaddr_in me{};
    me.sin_family = AF_INET;
    me.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    REQUIRE(::bind(fd, reinterpret_cast<sockaddr*>(&me), sizeof me) == 0);
    to.sin_family = AF_INET;
    to.sin_port = htons(static_cast<std::uint16_t>(port));
    to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  }
  ~TestPeer() { ::close(fd); }
  TestPeer(const TestPeer&) = delete;
  TestPeer& operator=(const TestPeer&) = delete;
  void send(const void* d, std::size_t n) const { ::sendto(fd, d, n, 0, reinterpret_cast<const sockaddr*>(&to), sizeof to); }
  ssize_t recv(void* d, std::size_t n) const { return ::recv(fd, d, n, MSG_DONTWAIT); }
};
}  // namespace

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

TEST_CASE("udp packets, version 2: the arm's layout read by hand, every kind of damage caught") {
  ArmSensorPacket p;
  p.sequence = 41;
  p.time_ns = 987654321ULL;
  p.epoch = 0x5a5a;
  p.n_joints = 9;
  for (std::size_t i = 0; i < 9; ++i) p.position[i] = 0.1 * static_cast<double>(i) - 0.3;
  p.has_wrench = true;
  p.force_n = {1.5, -2.5, -700.25};
  p.moment_nm = {3.0, 40.5, -0.125};
  std::uint8_t b[kMaxArmPacketSize];
  const std::size_t n = encode(p, b);
  REQUIRE(n == 28 + 8 * 9 + 48);
  REQUIRE(n == arm_sensor_packet_size(9, true));
  // The fields where loopsmith-files(5) puts them (this host is little-endian, as the wire).
  auto f64 = [&](std::size_t at) {
    double d;
    std::memcpy(&d, b + at, 8);
    return d;
  };
  auto u16 = [&](std::size_t at) { return static_cast<unsigned>(b[at] | (b[at + 1] << 8)); };
  CHECK(std::memcmp(b, "LSMS", 4) == 0);
  CHECK(u16(4) == 2);
  CHECK(u16(6) == 0x5a5a);
  CHECK(u16(20) == 9);
  CHECK(u16(22) == 1);
  CHECK(f64(24 + 8 * 4) == p.position[4]);
  CHECK(f64(24 + 8 * 9 + 16) == -700.25);
  CHECK(f64(24 + 8 * 9 + 40) == -0.125);
  std::uint32_t crc;
  std::memcpy(&crc, b + n - 4, 4);
  CHECK(crc == crc32(b, n - 4));
  ArmSensorPacket q;
  REQUIRE(decode(b, n, &q) == PacketError::kNone);
  CHECK(q.sequence == 41);
  CHECK(q.epoch == 0x5a5a);
  CHECK(q.n_joints == 9);
  CHECK(q.position[8] == p.position[8]);
  CHECK(q.has_wrench);
  CHECK(q.moment_nm[1] == 40.5);
  CHECK(decode(b, n - 1, &q) == PacketError::kSize);
  CHECK(decode(b, 27, &q) == PacketError::kSize);
  for (std::size_t i = 0; i < n; ++i) {
    std::uint8_t c[kMaxArmPacketSize];
    std::memcpy(c, b, n);
    c[i] ^= 0x04;  // any single flipped bit is rejected
    CHECK(decode(c, n, &q) != PacketError::kNone);
  }
  // n and flags are checked before the size: a zero or a 17th joint, an unknown flag.
  for (const auto& [nj, flags, err] : {std::tuple{0u, 1u, PacketError::kJoints}, std::tuple{17u, 1u, PacketError::kJoints},
                                      std::tuple{9u, 3u, PacketError::kFlags}}) {
    std::uint8_t c[kMaxArmPacketSize];
    std::memcpy(c, b, n);
    c[20] = static_cast<std::uint8_t>(nj), c[21] = 0, c[22] = static_cast<std::uint8_t>(flags);
    CHECK(decode(c, n, &q) == err);
  }
  // Without the wrench, 48 bytes fewer.
  p.has_wrench = false;
  CHECK(encode(p, b) == 28 + 8 * 9);
  p.n_joints = 0;
  CHECK(encode(p, b) == 0);
  // The command packet.
  ArmCommandPacket c;
  c.sequence = 41;
  c.n_joints = 3;
  c.command_counts = {1.0, -2047.0, 0.5};
  c.status = {0, 2, 3};
  const std::size_t m = encode(c, b);
  REQUIRE(m == 16 + 10 * 3);
  CHECK(u16(6) == 3);
  CHECK(f64(12 + 8) == -2047.0);
  CHECK(u16(12 + 24 + 4) == 3);
  ArmCommandPacket d;
  REQUIRE(decode(b, m, &d) == PacketError::kNone);
  CHECK(d.command_counts[2] == 0.5);
  CHECK(d.status[1] == 2);
  b[m - 1] ^= 1;
  CHECK(decode(b, m, &d) == PacketError::kChecksum);
  // A version-1 decoder refuses version 2, and the other way round.
  SensorPacket v1;
  p.n_joints = 1;
  encode(p, b);
  CHECK(decode(b, arm_sensor_packet_size(1, false), &v1) != PacketError::kNone);
  encode(SensorPacket{1, 0, 0.5}, b);
  CHECK(decode(b, kSensorPacketSize, &q) == PacketError::kVersion);
}

TEST_CASE("udp backend, version 2: an arm's joints and its base wrench in, its commands out, another arm's packets refused") {
  UdpIo io("127.0.0.1:0", "", 3, 3, true);
  const TestPeer peer(io.port());
  auto send = [&](std::uint32_t seq, std::uint16_t joints, bool wrench) {
    ArmSensorPacket p;
    p.sequence = seq;
    p.n_joints = joints;
    p.has_wrench = wrench;
    for (std::size_t i = 0; i < joints; ++i) p.position[i] = 0.01 * static_cast<double>(seq) + static_cast<double>(i);
    p.force_n = {0.0, 0.0, -750.0 - seq};
    std::uint8_t b[kMaxArmPacketSize];
    peer.send(b, encode(p, b));
    std::this_thread::sleep_for(2ms);
  };
  ArmReading r;
  send(1, 3, true);
  io.read(r);
  CHECK_FALSE(io.starved());
  CHECK(r.position[2] == Approx(2.01));
  CHECK(r.base.force.z() == -751.0);
  // Another arm's packets: two joints, or no wrench, or version 1.
  send(2, 2, true);
  send(3, 3, false);
  std::uint8_t v1[kSensorPacketSize];
  encode(SensorPacket{4, 0, 9.0}, v1);
  peer.send(v1, sizeof v1);
  std::this_thread::sleep_for(2ms);
  io.read(r);
  CHECK(io.counters().mismatched == 3);
  CHECK(r.position[2] == Approx(2.01));  // still the last packet of this arm
  // The answer: one version-2 command packet with the three commands and statuses.
  io.report_status({0, 2, 3});
  io.write({5.0, -6.0, 0.0});
  std::this_thread::sleep_for(2ms);
  std::uint8_t in[kMaxArmPacketSize];
  const ssize_t got = peer.recv(in, sizeof in);
  REQUIRE(got == static_cast<ssize_t>(arm_command_packet_size(3)));
  ArmCommandPacket c;
  REQUIRE(decode(in, static_cast<std::size_t>(got), &c) == PacketError::kNone);
  CHECK(c.sequence == 1);
  CHECK(c.command_counts[1] == -6.0);
  CHECK(c.status[1] == 2);
  CHECK_THROWS(UdpIo("127.0.0.1:0", "", 3, 17, false));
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
  const TestPeer peer(port);
  auto send_raw = [&](const void* d, std::size_t n) { peer.send(d, n); };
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
      const ssize_t n = peer.recv(b, sizeof b);  // never wait: the peer must keep sending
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
  const TestPeer peer(io.port());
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
    // From packet 30 on the joint reads 2 rad: out of range. (Every one of them, so that the
    // check does not hang on one packet: a loaded machine can deliver two in one period, and the
    // loop takes the newest.)
    encode(SensorPacket{s, 0, s >= 30 ? 2.0 : 0.0}, b);
    peer.send(b, sizeof b);
    std::this_thread::sleep_for(5ms);
    std::uint8_t in[64];
    for (ssize_t n; (n = peer.recv(in, sizeof in)) > 0;) {
      CommandPacket c;
      if (decode(in, static_cast<std::size_t>(n), &c) == PacketError::kNone) got.push_back(c);
    }
  }
  stop.store(true);
  loop.join();
  CHECK(arm.servo(0).fault() == ServoFault::kMeasurementOutOfRange);
  // The last answer before the bad readings is the servo's command; the first answer to one is
  // the safe output, in the period it arrived.
  const CommandPacket* before = nullptr;
  const CommandPacket* at = nullptr;
  for (const auto& c : got) {
    if (c.sequence < 30 && (!before || c.sequence > before->sequence)) before = &c;
    if (c.sequence >= 30 && (!at || c.sequence < at->sequence)) at = &c;
  }
  REQUIRE(before);
  REQUIRE(at);
  CHECK(before->sequence >= 20);
  CHECK(before->command_counts == Approx(10.0));
  CHECK(at->command_counts == 0.0);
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
  const TestPeer peer(io.port());
  auto send = [&](std::uint16_t epoch, std::uint32_t seq, double pos) {
    std::uint8_t b[kSensorPacketSize];
    encode(SensorPacket{seq, 0, pos, epoch}, b);
    peer.send(b, sizeof b);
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
}
