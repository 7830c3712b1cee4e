// An example I/O process for `servo-run --io udp` (loopsmith-files(5), "UDP packets"): it
// simulates an arm's joints from a plant of a plant set, sends one version-2 sensor packet with
// every joint each period and applies the command packets it gets back (--v1: one joint, the
// version-1 packets). Replace the simulation with the rig's I/O and this is the bridge a real
// arm needs.
//
//   loopsmith-udp-peer PLANTS.toml [PLANT_NAME] [--joints 6] [--to 127.0.0.1:49152] [--rate 120]
//                      [--seconds 20] [--v1]
#include <arpa/inet.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "loopsmith/io/plant_set.hpp"
#include "loopsmith/runtime/udp_io.hpp"
#include "loopsmith/runtime/udp_packet.hpp"
#include "loopsmith/sim/joint_sim.hpp"
#include "loopsmith/model/plant.hpp"

using namespace loopsmith;

int main(int argc, char** argv) {
  std::string plants, name, to = "127.0.0.1:49152";
  double rate = 120.0, seconds = 20.0;
  int joints = 1;
  bool v1 = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--to" && i + 1 < argc) to = argv[++i];
    else if (a == "--rate" && i + 1 < argc) rate = std::stod(argv[++i]);
    else if (a == "--seconds" && i + 1 < argc) seconds = std::stod(argv[++i]);
    else if (a == "--joints" && i + 1 < argc) joints = std::stoi(argv[++i]);
    else if (a == "--v1") v1 = true;
    else if (plants.empty()) plants = a;
    else name = a;
  }
  if (plants.empty() || joints < 1 || joints > static_cast<int>(runtime::kMaxJoints) || (v1 && joints != 1)) {
    std::fprintf(stderr, "usage: loopsmith-udp-peer PLANTS.toml [PLANT_NAME] [--joints N (1..16)] [--to ADDR:PORT] "
                         "[--rate HZ] [--seconds S] [--v1 (one joint, version-1 packets)]\n");
    return 2;
  }
  try {
    const auto set = io::read_plant_set(plants);
    const model::Plant* p = &model::pick_plant(set, name);
    sim::JointSimOptions so;
    so.sample_time_s = 1.0 / rate;
    std::vector<sim::JointSim> arm;
    arm.reserve(static_cast<std::size_t>(joints));
    for (int j = 0; j < joints; ++j) arm.emplace_back(p->tf, so);
    sockaddr_in dst{};
    if (!runtime::parse_endpoint(to, &dst)) throw std::runtime_error("--to " + to + ": not ADDR:PORT");
    const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
    timespec next{};
    clock_gettime(CLOCK_MONOTONIC, &next);
    const long period_ns = static_cast<long>(1e9 / rate);
    std::uint32_t seq = 0;
    // A stream epoch drawn anew at every start, nonzero: servo-run tells this peer's restart
    // (sequences from 1 again) from late packets by it (loopsmith-files(5), UDP packets).
    std::random_device rd;
    const auto epoch = static_cast<std::uint16_t>(1 + rd() % 65535);
    long commands = 0;
    for (long k = 0; k < static_cast<long>(seconds * rate); ++k) {
      std::uint8_t b[runtime::kMaxArmPacketSize];
      timespec now{};
      clock_gettime(CLOCK_MONOTONIC, &now);
      const std::uint64_t t_ns = static_cast<std::uint64_t>(now.tv_sec) * 1000000000ULL + static_cast<std::uint64_t>(now.tv_nsec);
      std::size_t size = 0;
      if (v1) {
        runtime::encode(runtime::SensorPacket{++seq, t_ns, arm[0].measure(), epoch}, b);
        size = runtime::kSensorPacketSize;
      } else {
        // Version 2: every joint in one packet.
        runtime::ArmSensorPacket sp;
        sp.sequence = ++seq;
        sp.time_ns = t_ns;
        sp.epoch = epoch;
        sp.n_joints = static_cast<std::uint16_t>(joints);
        for (std::size_t j = 0; j < arm.size(); ++j) sp.position[j] = arm[j].measure();
        size = runtime::encode(sp, b);
      }
      ::sendto(fd, b, size, 0, reinterpret_cast<sockaddr*>(&dst), sizeof dst);
      next.tv_nsec += period_ns;
      while (next.tv_nsec >= 1000000000L) next.tv_nsec -= 1000000000L, ++next.tv_sec;
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
      // Apply the newest commands that came back during the period (0 if none).
      std::array<double, runtime::kMaxJoints> u{};
      std::uint8_t in[runtime::kMaxArmPacketSize];
      for (;;) {
        const ssize_t n = ::recv(fd, in, sizeof in, MSG_DONTWAIT);
        if (n <= 0) break;
        runtime::CommandPacket c1;
        runtime::ArmCommandPacket c2;
        if (v1 && runtime::decode(in, static_cast<std::size_t>(n), &c1) == runtime::PacketError::kNone) {
          u[0] = c1.command_counts;
          ++commands;
        } else if (!v1 && runtime::decode(in, static_cast<std::size_t>(n), &c2) == runtime::PacketError::kNone &&
                   c2.n_joints == joints) {
          u = c2.command_counts;
          ++commands;
        }
      }
      for (std::size_t j = 0; j < arm.size(); ++j) arm[j].apply(u[j]);
    }
    std::printf("udp-peer: %u sensor packets sent, %ld commands applied, joints at", seq, commands);
    for (const auto& j : arm) std::printf(" %.6f", j.joint_position());
    std::printf(" rad\n");
    ::close(fd);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "udp-peer: %s\n", e.what());
    return 2;
  }
  return 0;
}
