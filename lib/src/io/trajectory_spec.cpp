#include "loopsmith/io/trajectory_spec.hpp"

#include <cmath>
#include <algorithm>
#include <optional>
#include <fmt/format.h>
#include <sstream>
#include <vector>

#include "loopsmith/error.hpp"
#include "loopsmith/io/log_csv.hpp"
#include "loopsmith/io/units.hpp"

namespace loopsmith::io {

runtime::Trajectory read_trajectory_csv(const std::string& path, const std::string& column) {
  const model::LogTable table = read_log_csv(path);
  const auto& t = table.get("t", "");
  const auto& r = table.get(column, "");
  runtime::Trajectory traj;
  traj.kind = runtime::Trajectory::Kind::kTable;
  for (std::size_t k = 0; k < t.size(); ++k) {
    if (!std::isfinite(t[k]) || !std::isfinite(r[k]))
      throw InputError(path, table.lines[k], fmt::format("a trajectory row is t,{} (finite numbers)", column));
    if (k > 0 && !(t[k] > t[k - 1])) throw InputError(path, table.lines[k], "times must increase");
  }
  traj.t = t;
  traj.r = r;
  return traj;
}

runtime::Trajectory parse_trajectory(const std::string& spec, const std::string& what, const std::string& column) {
  const auto c = spec.find(':');
  const std::string kind = spec.substr(0, c);
  const std::string args = c == std::string::npos ? "" : spec.substr(c + 1);
  std::vector<std::string> a;
  std::stringstream ss(args);
  for (std::string item; std::getline(ss, item, ',');) a.push_back(item);
  runtime::Trajectory t;
  auto freq = [&](const std::string& s) {
    const double f = parse_quantity(s, Quantity::kFrequency, what + " " + kind);
    if (!(f > 0.0)) throw UsageError(fmt::format("{} {}: the frequency {} must be positive", what, spec, s));
    return f;
  };
  auto need = [&](std::size_t n, const char* form) {
    if (a.size() != n) throw UsageError(fmt::format("{} {}: write {}", what, spec, form));
  };
  if (kind == "step") {
    need(1, "step:ANGLE, e.g. step:5deg");
    t.kind = runtime::Trajectory::Kind::kStep;
    t.amplitude_rad = parse_angle(a[0], what + " step");
  } else if (kind == "ramp") {
    need(1, "ramp:RATE, e.g. ramp:1deg/s");
    t.kind = runtime::Trajectory::Kind::kRamp;
    t.rate_rad_s = parse_quantity(a[0], Quantity::kAngularRate, what + " ramp");
  } else if (kind == "triangle" || kind == "sine") {
    need(2, "triangle:ANGLE,FREQ or sine:ANGLE,FREQ, e.g. sine:1deg,0.1Hz (FREQ in Hz, kHz or rad/s)");
    t.kind = kind == "sine" ? runtime::Trajectory::Kind::kSine : runtime::Trajectory::Kind::kTriangle;
    t.amplitude_rad = parse_angle(a[0], what + " " + kind);
    t.frequency_hz = freq(a[1]);
  } else if (kind == "csv") {
    need(1, "csv:FILE (columns t [s] and r [rad])");
    t = read_trajectory_csv(a[0], column);
  } else {
    throw UsageError(fmt::format("{} {}: use step:, ramp:, triangle:, sine: or csv:", what, spec));
  }
  return t;
}

JointValue split_joint_value(const std::string& v, const std::vector<std::string>& joints, bool value_is_spec) {
  const auto eq = v.find('=');
  if (eq == std::string::npos || (value_is_spec && v.find(':') < eq)) return {"", v};
  const std::string name = v.substr(0, eq);
  if (std::find(joints.begin(), joints.end(), name) == joints.end()) {
    std::string have;
    for (const auto& n : joints) have += (have.empty() ? "" : ", ") + n;
    throw UsageError(fmt::format("{:?}: no joint {:?} in this run (its joints: {})", v, name, have));
  }
  return {name, v.substr(eq + 1)};
}

std::vector<runtime::Trajectory> parse_joint_trajectories(const std::vector<std::string>& specs,
                                                          const std::vector<std::string>& joints, const std::string& what) {
  std::vector<std::optional<runtime::Trajectory>> out(joints.size());
  for (const auto& s : specs) {
    const JointValue jv = split_joint_value(s, joints, true);
    for (std::size_t i = 0; i < joints.size(); ++i) {
      if (!jv.joint.empty() && jv.joint != joints[i]) continue;
      const std::string column = jv.joint.empty() && joints.size() > 1 ? "r_" + joints[i] : "r";
      out[i] = parse_trajectory(jv.value, what, column);
    }
  }
  std::vector<runtime::Trajectory> refs;
  for (std::size_t i = 0; i < joints.size(); ++i) {
    if (!out[i])
      throw UsageError(fmt::format("{}: joint {:?} has none (give SPEC for every joint, or {}=SPEC)", what, joints[i], joints[i]));
    refs.push_back(std::move(*out[i]));
  }
  return refs;
}

}  // namespace loopsmith::io
