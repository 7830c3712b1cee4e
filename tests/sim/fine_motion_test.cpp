// The fine-motion tasks, the controllers' wiring and the rest test, each against something
// computed another way: the planar two-link geometry for the circle, the waveforms' closed
// forms, the Routh limit of the P loop for oscillation, P control written two ways.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "loopsmith/io/basesensor_gains.hpp"
#include "loopsmith/sim/fine_motion.hpp"

using namespace loopsmith;

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;

// The tool point in the arm's vertical plane (radial, up) from joints 2 and 3, by hand: frame 1
// at the base origin with z1 horizontal, the upper arm a2 at q2 above the radial, the forearm and
// tool (a3 + tool) at q2 + q3.
Eigen::Vector2d planar_tool(const sim::FineMotionSetup& s, const Eigen::Vector3d& q) {
  const auto links = runtime::titan_ii_links();
  const double a2 = links[1].a, l3 = links[2].a + s.arm.tool_length_m;
  return {links[0].a + a2 * std::cos(q(1)) + l3 * std::cos(q(1) + q(2)),
          links[0].d + a2 * std::sin(q(1)) + l3 * std::sin(q(1) + q(2))};
}
}  // namespace

TEST_CASE("fine motion: the references are the paper's waveforms", "[sim][fine]") {
  const sim::FineMotionSetup s;
  const auto tasks = sim::paper_tasks();
  REQUIRE(tasks.size() == 5);
  const double T = s.arm.control_period_s;
  // Triangle, 1.5 deg at 0.1 Hz: sample k is the reference at (k + 1) T.
  const auto tri = sim::task_reference(s, tasks[0]);
  REQUIRE(tri.size() == static_cast<std::size_t>(std::lround(20.0 / T)));
  for (std::size_t k = 0; k < tri.size(); k += 97) {
    const double t = (static_cast<double>(k) + 1.0) * T, ph = std::fmod(0.1 * t, 1.0);
    const double want = 1.5 * kDeg * (ph < 0.25 ? 4 * ph : ph < 0.75 ? 2 - 4 * ph : 4 * ph - 4);
    CHECK(tri[k](2) - s.q0(2) == Approx(want).margin(1e-12));
    CHECK(tri[k](1) == s.q0(1));
  }
  const auto sine = sim::task_reference(s, tasks[3]);
  CHECK(tasks[3].payload_n == 210.0);
  CHECK(tasks[3].name.find("payload") != std::string::npos);
  const double t = 357.0 * T;
  CHECK(sine[356](2) - s.q0(2) == Approx(kDeg * std::sin(2.0 * std::numbers::pi * 0.1 * t)).margin(1e-12));

  // Circle: every sample's tool point 15 mm from the centre, by the planar geometry.
  const auto circ = sim::task_reference(s, tasks[4]);
  CHECK(tasks[4].duration_s == Approx(60.0 / 0.166));
  const Eigen::Vector2d p0 = planar_tool(s, s.q0), centre = p0 - Eigen::Vector2d(0.015, 0.0);
  double worst = 0.0;
  for (const auto& q : circ) {
    CHECK(q(0) == s.q0(0));
    worst = std::max(worst, std::abs((planar_tool(s, q) - centre).norm() - 0.015));
  }
  CHECK(worst < 1e-10);
  // A quarter of the way round it is at the top.
  const auto& top = circ[circ.size() / 4 - 1];
  CHECK((planar_tool(s, top) - (centre + Eigen::Vector2d(0.0, 0.015))).norm() < 1e-5);
}

TEST_CASE("fine motion: gains carried by inertia keep each loop's products", "[sim][fine]") {
  const sim::FineMotionSetup s;
  const auto g = sim::joint_gains(s, {188.0, 94.0, 0.5});
  const Eigen::Vector3d J = sim::reference_inertias(s);
  for (std::size_t i = 0; i < 3; ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    CHECK(g.K_ff[i] * g.K_p[i] == Approx(94.0 * 188.0));
    CHECK(g.K_int[i] * g.K_p[i] == Approx(0.5 * 188.0));
    CHECK(g.K_int[i] * J(k) == Approx(0.5 * J(2)));
  }
  CHECK(g.K_p[2] == 188.0);
}

TEST_CASE("fine motion: P + base sensor with the torque loop off is P control", "[sim][fine]") {
  // Eq. 8 with K_int = 0 is V = K_ff K_p e: the PI loop with k_p = K_ff K_p and k_i = 0.
  sim::FineMotionSetup s;
  const auto task = sim::paper_tasks()[1];
  const auto bs = sim::run_task(s, task, model::BaseSensorTuning{200.0, 75.0, 0.0});
  const auto p = sim::run_task(s, task, model::PiGains{15000.0, 0.0});
  CHECK(bs.rms == Approx(p.rms).epsilon(0.02));
  CHECK(bs.max == Approx(p.max).epsilon(0.05));
  // And runs are reproducible.
  CHECK(sim::run_task(s, task, model::PiGains{15000.0, 0.0}).rms == p.rms);
}

TEST_CASE("fine motion: the rest test tells oscillation from hunting", "[sim][fine]") {
  // The P loop on K / (a s^3 + b s^2 + s) is stable below k_p = b / (a K) (Routh). Well below,
  // the joint hunts (stick, slip) but is stuck most of the time; well above it keeps moving.
  const sim::FineMotionSetup s;
  const auto& d = s.arm.plant.den();
  const double K = s.arm.plant.num()[0], a = d[3], b = d[2];
  const double routh = b / (a * K);
  const auto below = sim::rest_motion(s, model::PiGains{0.5 * routh, 0.0});
  const auto above = sim::rest_motion(s, model::PiGains{2.0 * routh, 0.0});
  CHECK(below.moving_fraction < 0.4);
  CHECK(above.moving_fraction > 0.8);
  CHECK(above.reversals_per_s > 4.0);
  CHECK(above.peak_to_peak_rad > 5.0 * below.peak_to_peak_rad);
}

TEST_CASE("fine motion: the torque loop's velocity feedback raises the position gain's limit", "[sim][fine]") {
  // BaseSensorLoop's derivation: a s^4 + b s^3 + (1 + g) s^2 + K P s + K I, so Routh's limit on P
  // is b (1 + g) / (a K) for small I: five times PI's at g = 4 (less the 7 ms hold's share).
  // At twice PI's limit the joint oscillates with g ~ 0, as PI does, and stays at rest with g = 4.
  const sim::FineMotionSetup s;
  const auto& d = s.arm.plant.den();
  const double routh = d[2] / (d[3] * s.arm.plant.num()[0]);
  const double P = 2.0 * routh, I = 1.0e5;
  CHECK(sim::rest_motion(s, model::PiGains{P, I}).moving_fraction > 0.9);
  CHECK(sim::rest_motion(s, sim::from_loop(s, {P, I, 0.01})).moving_fraction > 0.9);
  CHECK(sim::rest_motion(s, sim::from_loop(s, {P, I, 4.0})).moving_fraction < 0.3);
  // The coordinates go both ways.
  const auto back = sim::to_loop(s, sim::from_loop(s, {P, I, 4.0}));
  CHECK(back.P == Approx(P));
  CHECK(back.I == Approx(I));
  CHECK(back.g == Approx(4.0));
}

TEST_CASE("fine motion: the gain file's joints, run by the runtime controller, are what was evaluated",
          "[sim][fine]") {
  // The bundled file's [[joint]] gains through runtime::BaseSensorController on the arm, by
  // hand, against run_task on its [tuning] gains.
  const auto file = io::read_basesensor_gains(LOOPSMITH_DATA_DIR "/titan2/basesensor-gains.toml");
  const sim::FineMotionSetup s;
  const auto task = sim::paper_tasks()[1];
  const auto ref = sim::task_reference(s, task);
  sim::TitanArm arm(s.arm, s.q0);
  runtime::BaseSensorController<3> c(runtime::BaseSensorEstimator<3>(runtime::titan_ii_links()), file.joints,
                                     file.sample_time_s);
  c.start(arm.base_sensor());
  double sum = 0.0;
  for (const auto& qd : ref) {
    std::array<double, 3> u{};
    c.step({qd(0), qd(1), qd(2)}, arm.resolver(), arm.base_sensor(), u);
    arm.step(u);
    sum += std::pow((qd(2) - arm.q()(2)) / kDeg, 2);
  }
  const double rms = std::sqrt(sum / static_cast<double>(ref.size()));
  CHECK(rms == Approx(sim::run_task(s, task, file.tuning).rms).epsilon(1e-9));
}
