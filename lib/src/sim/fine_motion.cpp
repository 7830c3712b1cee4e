#include "loopsmith/runtime/hardware.hpp"
#include "loopsmith/sim/fine_motion.hpp"

#include "loopsmith/units.hpp"

#include <fmt/format.h>

#include "loopsmith/error.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace loopsmith::sim {

namespace {


// K of the plant K / (a s^3 + b s^2 + s): the joint's velocity gain. Unit: [rad/(counts s)]
double velocity_gain(const FineMotionSetup& s) { return s.arm.plant.num()[0] / s.arm.plant.den()[1]; }

// Unit triangle wave: 0 at t = 0, rising to 1 at a quarter period.
double triangle(double phase) {
  const double p = phase - std::floor(phase);
  return p < 0.25 ? 4.0 * p : p < 0.75 ? 2.0 - 4.0 * p : 4.0 * p - 4.0;
}

// Joints 2 and 3 placing the tool point at p (joint 1 fixed): Newton from q, the arm's own
// forward kinematics, a numerical 2x2 Jacobian (the plane of joints 2 and 3 is vertical).
Eigen::Vector3d inverse_kinematics(const TitanArm& arm, const Eigen::Vector3d& p, Eigen::Vector3d q) {
  const double c1 = std::cos(q(0)), s1 = std::sin(q(0));
  const auto plane = [&](const Eigen::Vector3d& x) { return Eigen::Vector2d(c1 * x(0) + s1 * x(1), x(2)); };
  const Eigen::Vector2d target = plane(p);
  for (int it = 0; it < 20; ++it) {
    const Eigen::Vector2d r = target - plane(arm.tool_point(q));
    if (r.norm() < 1e-13) break;
    Eigen::Matrix2d J;
    for (int k = 0; k < 2; ++k) {
      Eigen::Vector3d qh = q;
      const double h = 1e-7;
      qh(k + 1) += h;
      J.col(k) = (plane(arm.tool_point(qh)) - plane(arm.tool_point(q))) / h;
    }
    const Eigen::Vector2d dq = J.lu().solve(r);
    q(1) += dq(0);
    q(2) += dq(1);
  }
  return q;
}

TitanArmOptions arm_options(const FineMotionSetup& s, double payload_n) {
  TitanArmOptions o = s.arm;
  o.payload_n = payload_n;
  return o;
}

struct PiLoop {
  model::PiGains g;
  double T, limit;
  std::array<double, 3> integral{};
  void start(const runtime::Wrench&) { integral.fill(0.0); }
  void step(const std::array<double, 3>& qd, const std::array<double, 3>& q, const runtime::Wrench&,
            std::array<double, 3>& u) {
    for (std::size_t i = 0; i < 3; ++i) {
      const double e = qd[i] - q[i];
      integral[i] = std::clamp(integral[i] + g.k_i * e * T, -limit, limit);
      u[i] = std::clamp(g.k_p * e + integral[i], -runtime::kDacMaxCounts, runtime::kDacMaxCounts);
    }
  }
};

struct BsLoop {
  runtime::BaseSensorController<3> c;
  void start(const runtime::Wrench& w) { c.start(w); }
  void step(const std::array<double, 3>& qd, const std::array<double, 3>& q, const runtime::Wrench& w,
            std::array<double, 3>& u) {
    c.step(qd, q, w, u);
  }
};

PiLoop make_loop(const FineMotionSetup& s, const model::PiGains& g) {
  return PiLoop{g, s.arm.control_period_s, s.integral_limit_counts, {}};
}

BsLoop make_loop(const FineMotionSetup& s, const model::BaseSensorTuning& g) {
  auto gains = joint_gains(s, g);
  return BsLoop{runtime::BaseSensorController<3>(runtime::BaseSensorEstimator<3>(runtime::titan_ii_links()), gains,
                                                 s.arm.control_period_s)};
}

template <class Gains>
TaskRun run(const FineMotionSetup& s, const FineMotionTask& t, const std::vector<Eigen::Vector3d>& ref,
            const Gains& g) {
  TitanArm arm(arm_options(s, t.payload_n), s.q0);
  auto loop = make_loop(s, g);
  loop.start(arm.base_sensor());
  TaskRun r;
  double sum = 0.0;
  const bool mm = t.shape == TaskShape::circle;
  for (const auto& qd : ref) {
    const std::array<double, 3> q = arm.resolver(), d{qd(0), qd(1), qd(2)};
    std::array<double, 3> u{};
    loop.step(d, q, arm.base_sensor(), u);
    arm.step(u);
    // The error at the end of the period, against the reference of that instant's period.
    const double e = mm ? 1e3 * (arm.tool_point(qd) - arm.tool_point(arm.q())).norm() : (qd(2) - arm.q()(2)) / kRadPerDeg;
    sum += e * e;
    r.max = std::max(r.max, std::abs(e));
  }
  r.rms = std::sqrt(sum / static_cast<double>(ref.size()));
  return r;
}

template <class Gains>
RestMotion rest(const FineMotionSetup& s, const Gains& g, const RestTest& rt) {
  TitanArm arm(arm_options(s, rt.payload_n), s.q0);
  auto loop = make_loop(s, g);
  loop.start(arm.base_sensor());
  const double T = s.arm.control_period_s;
  const std::array<double, 3> d{s.q0(0), s.q0(1) + rt.step_rad, s.q0(2) + rt.step_rad};
  const auto n_settle = static_cast<long>(std::lround(rt.settle_s / T));
  const auto n_all = n_settle + static_cast<long>(std::lround(rt.window_s / T));
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
  Eigen::Vector3d q_prev = arm.q(), dir = Eigen::Vector3d::Zero(), reversals = Eigen::Vector3d::Zero(),
                  moving = Eigen::Vector3d::Zero();
  for (long k = 0; k < n_all; ++k) {
    std::array<double, 3> u{};
    loop.step(d, arm.resolver(), arm.base_sensor(), u);
    arm.step(u);
    if (k >= n_settle) {
      lo = lo.cwiseMin(arm.q());
      hi = hi.cwiseMax(arm.q());
      for (int i = 0; i < 3; ++i) {
        const double dq = arm.q()(i) - q_prev(i);
        if (dq == 0.0) continue;
        moving(i) += 1.0;
        const double sg = dq > 0 ? 1.0 : -1.0;
        if (dir(i) != 0.0 && sg != dir(i)) reversals(i) += 1.0;
        dir(i) = sg;
      }
    }
    q_prev = arm.q();
  }
  const double n_win = static_cast<double>(n_all - n_settle);
  return {(hi - lo).maxCoeff(), reversals.maxCoeff() / rt.window_s, moving.maxCoeff() / n_win};
}

}  // namespace

std::vector<runtime::Trajectory> task_trajectories(const FineMotionSetup& s, const FineMotionTask& t) {
  const std::vector<Eigen::Vector3d> q = task_reference(s, t);
  std::vector<runtime::Trajectory> refs(3);
  for (std::size_t i = 0; i < 3; ++i) {
    refs[i].kind = runtime::Trajectory::Kind::kTable;
    for (std::size_t k = 0; k < q.size(); ++k) {
      refs[i].t.push_back(static_cast<double>(k) * s.arm.control_period_s);
      refs[i].r.push_back(q[k](static_cast<Eigen::Index>(i)));
    }
  }
  return refs;
}

std::vector<FineMotionTask> paper_tasks() {
  const double rev_s = 60.0 / 0.166;
  return {
      {"triangle 1.5 deg", "deg", TaskShape::triangle, 1.5 * kRadPerDeg, 0.1, 0.0, 20.0},
      {"triangle 0.5 deg", "deg", TaskShape::triangle, 0.5 * kRadPerDeg, 0.1, 0.0, 20.0},
      {"sine 1 deg", "deg", TaskShape::sine, 1.0 * kRadPerDeg, 0.1, 0.0, 20.0},
      {"sine 1 deg, 210 N payload", "deg", TaskShape::sine, 1.0 * kRadPerDeg, 0.1, 210.0, 20.0},
      {"circle 15 mm", "mm", TaskShape::circle, 0.015, 1.0 / rev_s, 0.0, rev_s},
  };
}

const std::vector<std::string>& task_ids() {
  static const std::vector<std::string> ids{"triangle-1.5", "triangle-0.5", "sine", "sine-payload", "circle"};
  return ids;
}

FineMotionTask task_by_id(const std::string& id) {
  const auto& ids = task_ids();
  for (std::size_t k = 0; k < ids.size(); ++k)
    if (ids[k] == id) return paper_tasks()[k];
  throw UsageError(fmt::format("unknown task `{}`: use triangle-1.5, triangle-0.5, sine, sine-payload or circle", id));
}

Eigen::Vector3d reference_inertias(const FineMotionSetup& s) {
  const TitanArm arm(arm_options(s, 0.0), s.q0);
  return arm.arm().mass_matrix(s.arm.reference_posture).diagonal();
}

model::BaseSensorTuning from_loop(const FineMotionSetup& s, const BaseSensorLoop& l) {
  const double K_int = l.g / (velocity_gain(s) * reference_inertias(s)(2));
  const double K_p = l.I / K_int;
  return {K_p, l.P / K_p, K_int};
}

BaseSensorLoop to_loop(const FineMotionSetup& s, const model::BaseSensorTuning& g) {
  return {g.K_ff * g.K_p, g.K_int * g.K_p, velocity_gain(s) * g.K_int * reference_inertias(s)(2)};
}

runtime::BaseSensorGains<3> joint_gains(const FineMotionSetup& s, const model::BaseSensorTuning& g) {
  const Eigen::Vector3d J = reference_inertias(s);
  runtime::BaseSensorGains<3> out;
  for (std::size_t i = 0; i < 3; ++i) {
    const double r = J(static_cast<Eigen::Index>(i)) / J(2);
    out.K_p[i] = g.K_p * r;
    out.K_ff[i] = g.K_ff / r;
    out.K_int[i] = g.K_int / r;
  }
  out.integral_limit_counts = s.integral_limit_counts;
  return out;
}

std::vector<Eigen::Vector3d> task_reference(const FineMotionSetup& s, const FineMotionTask& t) {
  const double T = s.arm.control_period_s;
  const auto n = static_cast<std::size_t>(std::lround(t.duration_s / T));
  std::vector<Eigen::Vector3d> ref(n, s.q0);
  if (t.shape == TaskShape::circle) {
    const TitanArm arm(arm_options(s, 0.0), s.q0);
    // The circle starts at the tool's point at q0 and turns in the arm's vertical plane.
    const Eigen::Vector3d p0 = arm.tool_point(s.q0);
    const Eigen::Vector3d radial(std::cos(s.q0(0)), std::sin(s.q0(0)), 0.0), up(0.0, 0.0, 1.0);
    const Eigen::Vector3d centre = p0 - t.amplitude * radial;
    Eigen::Vector3d q = s.q0;
    for (std::size_t k = 0; k < n; ++k) {
      const double w = 2.0 * std::numbers::pi * t.frequency_hz * (static_cast<double>(k) + 1.0) * T;
      q = inverse_kinematics(arm, centre + t.amplitude * (std::cos(w) * radial + std::sin(w) * up), q);
      ref[k] = q;
    }
    return ref;
  }
  for (std::size_t k = 0; k < n; ++k) {
    // The sample for period k is where the joint should be at its end.
    const double ph = t.frequency_hz * (static_cast<double>(k) + 1.0) * T;
    ref[k](2) += t.amplitude * (t.shape == TaskShape::triangle ? triangle(ph) : std::sin(2.0 * std::numbers::pi * ph));
  }
  return ref;
}

TaskRun run_task(const FineMotionSetup& s, const FineMotionTask& t, const std::vector<Eigen::Vector3d>& reference,
                 const model::PiGains& g) {
  return run(s, t, reference, g);
}
TaskRun run_task(const FineMotionSetup& s, const FineMotionTask& t, const std::vector<Eigen::Vector3d>& reference,
                 const model::BaseSensorTuning& g) {
  return run(s, t, reference, g);
}
TaskRun run_task(const FineMotionSetup& s, const FineMotionTask& t, const model::PiGains& g) {
  return run(s, t, task_reference(s, t), g);
}
TaskRun run_task(const FineMotionSetup& s, const FineMotionTask& t, const model::BaseSensorTuning& g) {
  return run(s, t, task_reference(s, t), g);
}
RestMotion rest_motion(const FineMotionSetup& s, const model::PiGains& g, const RestTest& r) { return rest(s, g, r); }
RestMotion rest_motion(const FineMotionSetup& s, const model::BaseSensorTuning& g, const RestTest& r) { return rest(s, g, r); }

}  // namespace loopsmith::sim
