// An example I/O process for `servo-run --io udp` (loopsmith-files(5), "UDP packets"): it
// simulates the joint from a plant of a plant set, sends a sensor packet every period and
// applies the command packets it gets back. Replace the simulation with the rig's I/O and this
// is the bridge a real joint needs.
//
//   loopsmith-udp-peer PLANTS.toml [PLANT_NAME] [--to 127.0.0.1:49152] [--rate 120] [--seconds 20]
#include <arpa/inet.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>

#include "loopsmith/io/plant_set.hpp"
#include "loopsmith/runtime/udp_io.hpp"
#include "loopsmith/runtime/udp_packet.hpp"
#include "loopsmith/sim/joint_sim.hpp"
#include "loopsmith/model/plant.hpp"

using namespace loopsmith;

int main(int argc, char** argv) {
  std::string plants, name, to = "127.0.0.1:49152";
  double rate = 120.0, seconds = 20.0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--to" && i + 1 < argc) to = argv[++i];
    else if (a == "--rate" && i + 1 < argc) rate = std::stod(argv[++i]);
    else if (a == "--seconds" && i + 1 < argc) seconds = std::stod(argv[++i]);
    else if (plants.empty()) plants = a;
    else name = a;
  }
  if (plants.empty()) {
    std::fprintf(stderr, "usage: loopsmith-udp-peer PLANTS.toml [PLANT_NAME] [--to ADDR:PORT] [--rate HZ] [--seconds S]\n");
    return 2;
  }
  try {
    const auto set = io::read_plant_set(plants);
    const model::Plant* p = &model::pick_plant(set, name);
    sim::JointSimOptions so;
    so.sample_time_s = 1.0 / rate;
    sim::JointSim joint(p->tf, so);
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
      std::uint8_t b[runtime::kSensorPacketSize];
      timespec now{};
      clock_gettime(CLOCK_MONOTONIC, &now);
      runtime::encode(runtime::SensorPacket{++seq, static_cast<std::uint64_t>(now.tv_sec) * 1000000000ULL +
                                                       static_cast<std::uint64_t>(now.tv_nsec),
                                            joint.measure(), epoch},
                      b);
      ::sendto(fd, b, sizeof b, 0, reinterpret_cast<sockaddr*>(&dst), sizeof dst);
      next.tv_nsec += period_ns;
      while (next.tv_nsec >= 1000000000L) next.tv_nsec -= 1000000000L, ++next.tv_sec;
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
      // Apply the newest command that came back during the period (0 if none).
      double u = 0.0;
      std::uint8_t in[64];
      for (;;) {
        const ssize_t n = ::recv(fd, in, sizeof in, MSG_DONTWAIT);
        if (n <= 0) break;
        runtime::CommandPacket c;
        if (runtime::decode(in, static_cast<std::size_t>(n), &c) == runtime::PacketError::kNone) {
          u = c.command_counts;
          ++commands;
        }
      }
      joint.apply(u);
    }
    std::printf("udp-peer: %u sensor packets sent, %ld commands applied, joint at %.6f rad\n", seq, commands,
                joint.joint_position());
    ::close(fd);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "udp-peer: %s\n", e.what());
    return 2;
  }
  return 0;
}
