// Eq. 1's gain file on each Table 1 plant, friction off, tracks a 5 deg step with the
// overshoot and settling time that the sampled linear closed loop predicts, within the
// resolver's quantization. The prediction is independent of the runtime: the closed loop
// T(z) = L/(1 + L) as z-polynomials, stepped by its difference equation.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "loopsmith/lti/state_space.hpp"
#include "loopsmith/analysis/limit_cycle.hpp"
#include "loopsmith/model/discrete_compensator.hpp"
#include "loopsmith/model/plant.hpp"
#include "loopsmith/io/compensator_file.hpp"
#include "loopsmith/io/plant_set.hpp"
#include "loopsmith/lti/discretize.hpp"
#include "loopsmith/runtime/executive.hpp"
#include "loopsmith/sim/arm_sim.hpp"
#include "loopsmith/sim/joint_sim.hpp"
#include "loopsmith/model/nonlinearity.hpp"
#include "test_util.hpp"

using namespace loopsmith;

namespace {

struct StepFigures {
  double peak = 0.0;
  double settling_s = 0.0;  // last time outside +-band of the step
};

StepFigures figures(const std::vector<double>& y, double step, double T, double band) {
  StepFigures f;
  for (std::size_t k = 0; k < y.size(); ++k) {
    f.peak = std::max(f.peak, y[k]);
    if (std::abs(y[k] - step) > band) f.settling_s = static_cast<double>(k + 1) * T;
  }
  return f;
}

// y[k] of T(z) = N(z)/D(z) for a step at k = 0, by the difference equation in powers of 1/z.
std::vector<double> z_step(const lti::Polynomial& num, const lti::Polynomial& den, double step, int n) {
  const int nd = den.degree();
  std::vector<double> a(static_cast<std::size_t>(nd) + 1), b(static_cast<std::size_t>(nd) + 1, 0.0);
  for (int i = 0; i <= nd; ++i) a[static_cast<std::size_t>(i)] = den[nd - i] / den[nd];
  for (int i = 0; i <= nd; ++i) b[static_cast<std::size_t>(i)] = num[nd - i] / den[nd];
  std::vector<double> y(static_cast<std::size_t>(n), 0.0);
  for (int k = 0; k < n; ++k) {
    double acc = 0.0;
    for (int i = 0; i <= nd; ++i)
      if (k - i >= 0) acc += b[static_cast<std::size_t>(i)] * step;
    for (int i = 1; i <= nd; ++i)
      if (k - i >= 0) acc -= a[static_cast<std::size_t>(i)] * y[static_cast<std::size_t>(k - i)];
    y[static_cast<std::size_t>(k)] = acc;
  }
  return y;
}

}  // namespace

TEST_CASE("closed loop: the simulated 5 deg step has the predicted overshoot and settling time") {
  const auto set = io::read_plant_set(test::data_path("titan2/elbow_plants.toml"));
  const auto comp = io::read_compensator(test::data_path("titan2/eq1_compensator.toml"));
  const double T = 1.0 / 120.0;
  const double step = 5.0 * std::numbers::pi / 180.0;
  const double count = 2.0 * std::numbers::pi / 4096.0;
  const auto d = model::discretize(comp, T, {});
  const int n = static_cast<int>(20.0 / T);
  for (const auto& p : set.plants) {
    INFO(p.name);
    // Prediction: the sampled linear loop as z-polynomials. The loop's output is the plant's
    // position sampled, one sample after the command (the runtime measures, then commands).
    const auto Lz = lti::to_z(lti::series(model::to_w_plane(d), lti::sampled_plant(lti::zpk(p.tf), T)));
    // y = L/(1+L) r with the measurement one step behind: y[k] measured before u[k] is applied
    // equals the output of L r/(1 + L) delayed by nothing extra (ZOH already delays one step).
    const auto pred = z_step(Lz.num(), Lz.den() + Lz.num(), step, n);
    const double band = 0.05 * step;
    const auto fp = figures(pred, step, T, band);
    // What a reading one resolver count off would make of the settling time: the prediction
    // entering the band widened or narrowed by a count.
    const double t_early = figures(pred, step, T, band + count).settling_s;
    const double t_late = figures(pred, step, T, band - count).settling_s;

    sim::JointSimOptions so;
    so.sample_time_s = T;
    so.friction = false;
    sim::JointSim joint(p.tf, so);
    runtime::Trajectory tr;
    tr.amplitude_rad = step;
    sim::ArmSimIo io({{&joint, 0, &tr}}, nullptr, 0, T);
    runtime::ArmLoop arm;
    arm.add_servo(model::to_servo_config(d, 2047.0, 1000.0, 0.0), {}, tr);
    runtime::SpscRing<runtime::LogRecord> ring(static_cast<std::size_t>(n) + 10);
    runtime::ExecutiveOptions eo{T, n, true};
    runtime::Executive ex(eo);
    const std::atomic<bool> stop{false};
    ex.run(arm, io, &ring, nullptr, stop);
    std::vector<double> y;
    runtime::LogRecord rec;
    while (ring.pop(rec)) y.push_back(rec.y);
    REQUIRE(y.size() == static_cast<std::size_t>(n));
    const auto fs = figures(y, step, T, band);
    CHECK(std::abs(fs.peak - fp.peak) <= 1.5 * count);  // the resolver reads in counts
    CHECK(fs.settling_s >= t_early - 2 * T);
    CHECK(fs.settling_s <= t_late + 2 * T);
    CHECK((fp.peak - step) / step > 0.0);                        // the prediction overshoots ...
    CHECK((fp.peak - step) / step < 0.15);                       // ... a little
  }
}

TEST_CASE("closed loop: the computation's delay and the plant's delay_s run as the checked loop predicts") {
  // compute_delay_samples = 1 in the executive (the command of sample k applied at k + 1) and a
  // transport delay of 1.5 samples in the simulated plant: the step response is the sampled
  // linear loop's with z^-1 and the modified z-transform of 1.5 T, i.e. 2.5 samples of delay at
  // the plant's input. DAC and resolver exact; the prediction expands a degree-10 loop with
  // roots crowded at z = 1 into z-polynomials, which holds some 1e-6 of the step (the delay-free
  // loop, run the same way, is held to the same bound), while the delays change it by 1e-2.
  const auto set = io::read_plant_set(test::data_path("titan2/elbow_plants.toml"));
  const auto comp = io::read_compensator(test::data_path("titan2/eq1_compensator.toml"));
  const double T = 1.0 / 120.0;
  const double step = 0.1 * std::numbers::pi / 180.0;
  const auto d = model::discretize(comp, T, {});
  const int n = static_cast<int>(10.0 / T);
  auto run = [&](const model::Plant& p, int compute_delay) {
    sim::JointSimOptions so;
    so.sample_time_s = T;
    so.friction = false;
    so.quantize_command = false;
    so.resolver_count_rad = 0.0;
    so.input_delay_s = p.delay_s;
    sim::JointSim joint(p.tf, so);
    runtime::Trajectory tr;
    tr.amplitude_rad = step;
    sim::ArmSimIo io({{&joint, 0, &tr}}, nullptr, 0, T);
    runtime::ArmLoop arm;
    runtime::JointLoopConfig lc;
    lc.compute_delay_samples = compute_delay;
    arm.add_servo(model::to_servo_config(d, 1e9, 1e9, 1.0), lc, tr);
    runtime::SpscRing<runtime::LogRecord> ring(static_cast<std::size_t>(n) + 10);
    runtime::ExecutiveOptions eo{T, n, true};
    runtime::Executive ex(eo);
    const std::atomic<bool> stop{false};
    ex.run(arm, io, &ring, nullptr, stop);
    std::vector<double> y, u;
    runtime::LogRecord rec;
    while (ring.pop(rec)) y.push_back(rec.y), u.push_back(rec.u);
    return std::pair{y, u};
  };
  auto worst = [&](const std::vector<double>& a, const std::vector<double>& b) {
    double e = 0.0;
    for (int k = 0; k < n; ++k) e = std::max(e, std::abs(a[static_cast<std::size_t>(k)] - b[static_cast<std::size_t>(k)]));
    return e / step;
  };
  for (auto p : set.plants) {
    INFO(p.name);
    const auto Lz0 = lti::to_z(lti::series(model::to_w_plane(d), lti::sampled_plant(lti::zpk(p.tf), T)));
    const auto pred0 = z_step(Lz0.num(), Lz0.den() + Lz0.num(), step, n);
    const auto [y0, u0] = run(p, 0);
    REQUIRE(y0.size() == static_cast<std::size_t>(n));
    CHECK(worst(y0, pred0) <= 2e-5);
    p.delay_s = 1.5 * T;
    const auto Lz = lti::to_z(lti::series(model::to_w_plane(d), model::loop_plant(p, T, T)));
    const auto pred = z_step(Lz.num(), Lz.den() + Lz.num(), step, n);
    const auto [y, u] = run(p, 1);
    REQUIRE(y.size() == static_cast<std::size_t>(n));
    CHECK(worst(y, pred) <= 2e-5);
    CHECK(u[0] == 0.0);  // the first period writes nothing computed yet
    CHECK(u[1] == u0[0]);  // and then the command of the period before
    // Without the two delays the response differs: the test sees them.
    CHECK(worst(pred0, pred) > 1e-2);
  }
}

TEST_CASE("closed loop: with friction on, no cycle larger than the describing function predicts") {
  const auto set = io::read_plant_set(test::data_path("titan2/elbow_plants.toml"));
  const auto comp = io::read_compensator(test::data_path("titan2/eq1_compensator.toml"));
  const double T = 1.0 / 120.0;
  const auto d = model::discretize(comp, T, {});
  const double count = 2.0 * std::numbers::pi / 4096.0;
  for (bool quantized : {false, true})
  for (double r : {1.5, 3.0}) {
    for (const auto& p : set.plants) {
      INFO(p.name << " r=" << r << (quantized ? " with DAC and resolver quantization" : " friction only"));
      // The prediction for the loop as it runs.
      const auto L = analysis::make_loop(comp.tf, p.tf, T);
      const auto e = model::make_stick_slip(0.001, r);
      const auto pred = analysis::find_limit_cycles(*e, L, {});
      REQUIRE(pred.cycles.size() == 1);
      // The joint, simulated with friction, DAC and resolver quantization, after a 5 deg step.
      sim::JointSimOptions so;
      so.sample_time_s = T;
      so.coulomb_deflection_rad = 0.001;
      so.stiction_ratio = r;
      so.quantize_command = quantized;
      so.resolver_count_rad = quantized ? count : 0.0;
      sim::JointSim joint(p.tf, so);
      runtime::ServoComp servo(model::to_servo_config(d, 2047.0, 1000.0, 1.0));
      runtime::Trajectory tr;
      tr.amplitude_rad = 5.0 * std::numbers::pi / 180.0;
      const int n = static_cast<int>(300.0 / T);
      double lo = 1e9, hi = -1e9;
      for (int k = 0; k < n; ++k) {
        const auto o = servo.step(tr.at(k * T), joint.measure());
        joint.apply(o.command_counts);
        if (k > n - static_cast<int>(60.0 / T)) {
          lo = std::min(lo, joint.joint_position());
          hi = std::max(hi, joint.joint_position());
        }
      }
      const double amplitude = 0.5 * (hi - lo);
      if (!quantized) {
        // Friction alone: the first harmonic errs on the large side (the exact cycle is smaller).
        CHECK(amplitude <= pred.cycles[0].joint_amplitude_rad);
      } else {
        // The resolver is a quantizer in the loop that the prediction does not model; the joint
        // then wanders within half a count more (at r = 1.5 its cycle is a fifth of a count).
        CHECK(amplitude <= pred.cycles[0].joint_amplitude_rad + 0.5 * count);
      }
    }
  }
}
