#include "loopsmith/runtime/servo_comp.hpp"

#include "loopsmith/runtime/executive.hpp"

#include <Eigen/Dense>
#include <atomic>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <new>
#include <numbers>
#include <random>
#include <thread>

#include "loopsmith/model/discrete_compensator.hpp"
#include "loopsmith/io/compensator_file.hpp"
#include "test_util.hpp"

// Every allocation in this test binary is counted, to prove step() makes none. Under
// AddressSanitizer, which owns operator new itself, the count is not taken.
// (GCC says so with __SANITIZE_ADDRESS__, clang with __has_feature.)
#if defined(__SANITIZE_ADDRESS__)
#define LOOPSMITH_COUNT_ALLOCATIONS 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define LOOPSMITH_COUNT_ALLOCATIONS 0
#endif
#endif
#ifndef LOOPSMITH_COUNT_ALLOCATIONS
#define LOOPSMITH_COUNT_ALLOCATIONS 1
#endif
namespace {
std::atomic<long> g_allocations{0};
}
#if LOOPSMITH_COUNT_ALLOCATIONS
void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
#endif

using namespace loopsmith;

namespace {
constexpr double kT = 1.0 / 120.0;
model::DiscreteCompensator eq1_discrete() {
  return model::discretize(io::read_compensator(test::data_path("titan2/eq1_compensator.toml")), kT, {});
}
runtime::ServoCompConfig unlimited(const model::DiscreteCompensator& d) {
  return model::to_servo_config(d, 1e30, 1e30, 1.0);  // no clamp, no saturation, no reduction
}
}  // namespace

TEST_CASE("ServoComp: its steady sinusoidal response is the design's discrete response (1e-9)") {
  const auto d = eq1_discrete();
  runtime::ServoComp s(unlimited(d));
  for (double w : {0.3, 2.0, 20.0}) {
    s.reset();
    // Run long enough for the 0.06 rad/s lag (16 s) to die out, then fit a sin + b cos + c.
    const int settle = static_cast<int>(1200.0 / kT), fit = 24000;
    Eigen::MatrixXd A(fit, 3);
    Eigen::VectorXd y(fit);
    for (int k = 0; k < settle + fit; ++k) {
      const double e = std::sin(w * k * kT);
      const auto out = s.step(e, 0.0);
      if (k >= settle) {
        const int i = k - settle;
        A(i, 0) = std::sin(w * k * kT);
        A(i, 1) = std::cos(w * k * kT);
        A(i, 2) = 1.0;
        y(i) = out.command_counts;
      }
    }
    const Eigen::Vector3d c = A.colPivHouseholderQr().solve(y);
    const std::complex<double> measured(c(0), c(1));  // u = Re{H} sin + Im{H} cos for e = sin
    const std::complex<double> h = d.at(w);
    INFO("w = " << w << " measured " << measured << " design " << h);
    CHECK(std::abs(measured - h) <= 1e-9 * std::abs(h));
  }
}

TEST_CASE("ServoComp: the integral path, its clamp and its reduction at a sign change, step by step") {
  runtime::ServoCompConfig cfg;
  cfg.sample_time_s = 0.01;
  cfg.n_sections = 0;  // integral path alone
  cfg.ki = 100.0;
  cfg.integral_limit_counts = 5.0;
  cfg.integral_sign_change_factor = 0.0;
  cfg.output_limit_counts = 1000.0;
  runtime::ServoComp s(cfg);
  // e = 1: I += 100 * 0.01 * (1 + 0)/2 = 0.5 first, then 1 a step.
  auto o = s.step(1.0, 0.0);
  CHECK(o.integral_counts == Approx(0.5));
  o = s.step(1.0, 0.0);
  CHECK(o.integral_counts == Approx(1.5));
  for (int k = 0; k < 10; ++k) o = s.step(1.0, 0.0);
  CHECK(o.integral_counts == 5.0);
  CHECK(o.status == runtime::ServoStatus::kIntegralClamped);
  // The error changes sign: the integral is cleared at once, then integrates (-1 + 1)/2 = 0.
  o = s.step(-1.0, 0.0);
  CHECK(o.integral_counts == Approx(0.0).margin(1e-15));
  o = s.step(-1.0, 0.0);
  CHECK(o.integral_counts == Approx(-1.0));
  // With a factor of one half instead.
  cfg.integral_sign_change_factor = 0.5;
  runtime::ServoComp h(cfg);
  for (int k = 0; k < 3; ++k) h.step(1.0, 0.0);  // 0.5, 1.5, 2.5
  CHECK(h.step(-1.0, 0.0).integral_counts == Approx(2.5 * 0.5 + 0.0));
}

TEST_CASE("ServoComp: the command saturates at the output limit") {
  auto cfg = model::to_servo_config(eq1_discrete(), 1000.0, 500.0, 0.0);
  runtime::ServoComp s(cfg);
  // A held error of 0.5 rad: the lead-lag part climbs toward 10000 counts/rad x 0.5 rad.
  runtime::ServoOutput o;
  for (int k = 0; k < 120 * 60; ++k) o = s.step(0.5, 0.0);
  CHECK(o.command_counts == 1000.0);
  CHECK(o.status == runtime::ServoStatus::kSaturated);
  for (int k = 0; k < 120 * 60; ++k) o = s.step(-0.5, 0.0);
  CHECK(o.command_counts == -1000.0);
}

TEST_CASE("ServoComp: a bad measurement gives the safe output in the same step and latches") {
  runtime::ServoComp s(model::to_servo_config(eq1_discrete(), 2047.0, 1000.0, 0.0), {-1.0, 1.0});
  CHECK(s.step(0.01, 0.0).command_counts != 0.0);
  auto o = s.step(0.01, std::nan(""));
  CHECK(o.command_counts == 0.0);
  CHECK(o.status == runtime::ServoStatus::kFault);
  CHECK(s.fault() == runtime::ServoFault::kNonFiniteMeasurement);
  o = s.step(0.01, 0.0);  // a good measurement does not clear it
  CHECK(o.command_counts == 0.0);
  CHECK(s.faulted());
  s.reset();
  CHECK_FALSE(s.faulted());
  CHECK(s.step(0.01, 0.0).command_counts != 0.0);
  CHECK(s.step(0.0, 1.5).status == runtime::ServoStatus::kFault);  // out of range
  CHECK(s.fault() == runtime::ServoFault::kMeasurementOutOfRange);
  s.reset();
  CHECK(s.step(std::numeric_limits<double>::infinity(), 0.0).status == runtime::ServoStatus::kFault);
}

TEST_CASE("ServoComp: a command that would not be finite gives the safe output and latches") {
  // Once sent as NaN with status ok: a reference of 1e306 rad (the sections overflow), and
  // sections of 1e308.
  runtime::ServoComp s(model::to_servo_config(eq1_discrete(), 2047.0, 1000.0, 0.0));
  runtime::ServoOutput o;
  for (int k = 0; k < 4; ++k) o = s.step(1e306, 0.0);
  CHECK(std::isfinite(o.command_counts));
  CHECK(o.command_counts == 0.0);
  CHECK(o.status == runtime::ServoStatus::kFault);
  CHECK(s.fault() == runtime::ServoFault::kNonFiniteCommand);
  CHECK(s.step(0.0, 0.0).command_counts == 0.0);  // latched
  s.reset();
  CHECK(s.step(0.01, 0.0).command_counts != 0.0);
  auto cfg = model::to_servo_config(eq1_discrete(), 2047.0, 1000.0, 0.0);
  cfg.sections[0] = {1e308, 1e308, 1e308, 0.0, 0.0};
  runtime::ServoComp big(cfg);
  bool faulted = false;
  for (int k = 0; k < 10; ++k) {
    o = big.step(1.0, 0.0);
    CHECK(std::isfinite(o.command_counts));
    faulted = faulted || o.status == runtime::ServoStatus::kFault;
  }
  CHECK(faulted);
}

TEST_CASE("ServoComp: switching gains is bumpless") {
  const auto d = eq1_discrete();
  auto a = model::to_servo_config(d, 2047.0, 2000.0, 1.0);
  auto b = a;
  for (auto& c : b.sections) c.b0 *= 2.0, c.b1 *= 2.0, c.b2 *= 2.0;  // twice the gain
  b.ki = 200.0;
  runtime::ServoComp s(a);
  double u = 0.0;
  for (int k = 0; k < 600; ++k) u = s.step(0.01, 0.0).command_counts;  // a steady error of 10 mrad
  REQUIRE(s.switch_gains(b));
  const double after = s.step(0.01, 0.0).command_counts;
  // Without the bumpless transfer the command would jump by the lead-lag part, about 100 counts.
  CHECK(std::abs(after - u) < 0.5);
  runtime::ServoComp naive(b);
  double un = 0.0;
  for (int k = 0; k < 600; ++k) un = naive.step(0.01, 0.0).command_counts;
  CHECK(std::abs(un - u) > 50.0);
}

TEST_CASE("ServoComp: step() allocates nothing over a million steps") {
  runtime::ServoComp s(model::to_servo_config(eq1_discrete(), 2047.0, 1000.0, 0.0));
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-0.01, 0.01);
  std::vector<double> meas(1000);
  for (auto& m : meas) m = u(rng);
  const long before = g_allocations.load();
  double acc = 0.0;
  for (int k = 0; k < 1000000; ++k) acc += s.step(0.001, meas[static_cast<std::size_t>(k % 1000)]).command_counts;
  const long after = g_allocations.load();
  if (!LOOPSMITH_COUNT_ALLOCATIONS) WARN("allocations are not counted under AddressSanitizer");
  CHECK(after == before);
  CHECK(std::isfinite(acc));
}

TEST_CASE("ArmLoop: a whole arm's periods (six servo joints, three base-sensor joints, resolvers, delay) allocate nothing") {
  runtime::Trajectory tr;
  tr.kind = runtime::Trajectory::Kind::kSine;
  tr.amplitude_rad = 0.02;
  tr.frequency_hz = 0.3;
  runtime::ArmLoop arm(runtime::FaultPolicy::kJoint);
  for (int i = 0; i < 6; ++i) {
    runtime::JointLoopConfig lc;
    lc.resolver_bits = i % 2 ? 12 : 0;
    lc.compute_delay_samples = i % 3 == 0 ? 1 : 0;
    arm.add_servo(model::to_servo_config(eq1_discrete(), 2047.0, 1000.0, 0.0), lc, tr);
  }
  runtime::BaseSensorGains<3> g;
  g.K_p = {10542.0, 11111.0, 2003.0};
  g.K_ff = {35.4, 33.5, 186.0};
  g.K_int = {365.0, 347.0, 1923.0};
  arm.add_base_sensor(runtime::BaseSensorController<3>(runtime::BaseSensorEstimator<3>(runtime::titan_ii_links()), g, kT), {},
                      {&tr, &tr, &tr});
  // A backend that closes each joint's loop through a crude integrator, in counts where the joint has a resolver.
  struct Io final : runtime::ArmIo {
    std::array<double, runtime::kMaxJoints> q{};
    void read(runtime::ArmReading& in) noexcept override {
      for (std::size_t i = 0; i < 9; ++i)
        in.position[i] = (i < 6 && i % 2) ? std::fmod(std::round(q[i] / (2.0 * std::numbers::pi / 4096.0)) + 4096.0, 4096.0) : q[i];
      in.base.force = Eigen::Vector3d(1.0, -2.0, -700.0 + q[8]);
      in.base.moment = Eigen::Vector3d(3.0, 40.0 + q[7], 0.5);
    }
    void write(const std::array<double, runtime::kMaxJoints>& u) noexcept override {
      for (std::size_t i = 0; i < 9; ++i) q[i] += 1e-6 * u[i];
    }
  } io;
  runtime::SpscRing<runtime::LogRecord> ring(1 << 12);
  std::thread drain([&] {
    runtime::LogRecord r;
    for (long got = 0; got < 100000L * 9;)
      if (ring.pop(r)) ++got;
  });
  runtime::Executive ex({kT, 100000, true});
  const std::atomic<bool> stop{false};
  const long before = g_allocations.load();
  const runtime::LoopStats st = ex.run(arm, io, &ring, nullptr, stop);
  const long after = g_allocations.load();
  drain.join();
  if (!LOOPSMITH_COUNT_ALLOCATIONS) WARN("allocations are not counted under AddressSanitizer");
  CHECK(after == before);
  CHECK(st.periods == 100000);
  CHECK(st.faults == 0);
}

TEST_CASE("SecondOrderLag: unit DC gain, -3 dB at its bandwidth") {
  runtime::SecondOrderLag f(4.0, 120.0);
  const auto& c = f.coefficients();
  auto H = [&](double w) {
    const std::complex<double> q = std::polar(1.0, -w / 120.0);
    return (c.b0 + c.b1 * q + c.b2 * q * q) / (1.0 + c.a1 * q + c.a2 * q * q);
  };
  CHECK(std::abs(H(0.0)) == Approx(1.0).epsilon(1e-12));
  CHECK(20.0 * std::log10(std::abs(H(2.0 * std::numbers::pi * 4.0))) == Approx(-3.0103).epsilon(1e-4));
  f.reset(2.0);
  CHECK(f.step(2.0) == Approx(2.0));
}

TEST_CASE("calibrate: least-squares scale and bias of a sensor channel") {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.01);
  std::vector<double> known, meas;
  for (int i = 0; i < 50; ++i) {
    known.push_back(-10.0 + 0.4 * i);
    meas.push_back(1.02 * known.back() + 0.7 + noise(rng));
  }
  const auto c = runtime::calibrate(known.data(), meas.data(), 50);
  CHECK(c.ok);
  CHECK(c.scale == Approx(1.02).epsilon(1e-3));
  CHECK(c.bias == Approx(0.7).epsilon(1e-2));
  CHECK(c.rms_residual < 0.02);
  const double same[] = {1.0, 1.0, 1.0};
  CHECK_FALSE(runtime::calibrate(same, same, 3).ok);
}
