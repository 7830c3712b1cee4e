#include "report/json.hpp"
#include "report/shown.hpp"
#include "loopsmith/report/basesensor_report.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace loopsmith::report {

std::string format_basesensor_table(const design::BaseSensorTuningResult& r) {
  std::string o = "# P + base sensor against PI, simulated Titan II ([MFBS] Tables 1-3)\n";
  o += fmt::format("# PI, 75 % rule:  k_p {:.6g} counts/rad, k_i {:.6g} counts/(rad s) (oscillation at {:.6g}, {:.6g}){}\n",
                   r.pi_rule.gains.k_p, r.pi_rule.gains.k_i, r.pi_rule.critical.k_p, r.pi_rule.critical.k_i,
                   r.pi_rule.found ? "" : " NOT FOUND");
  o += fmt::format("# PI, searched:   k_p {:.6g} counts/rad, k_i {:.6g} counts/(rad s)\n", r.pi_searched.k_p,
                   r.pi_searched.k_i);
  o += fmt::format("# P + base sensor (joint 3): K_p {:.6g} Nm/rad, K_ff {:.6g} counts/Nm, K_int {:.6g} counts/(Nm s)\n",
                   r.gains.K_p, r.gains.K_ff, r.gains.K_int);
  o += fmt::format("# at rest: slipping {:.0f} % of the time, {}\n", 100.0 * r.rest_moving_fraction,
                   r.rest_ok ? "not oscillating" : "OSCILLATING");
  o += fmt::format("{:<28} {:<4} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>11}\n", "task", "unit", "pi_rms", "pi_max",
                   "pi*_rms", "pi*_max", "bs_rms", "bs_max", "improvement");
  for (const auto& t : r.tasks)
    o += fmt::format("{:<28} {:<4} {:>9.4f} {:>9.4f} {:>9.4f} {:>9.4f} {:>9.4f} {:>9.4f} {:>10.1f}%\n", t.name, t.unit,
                     detail::Shown{t.pi.rms}, detail::Shown{t.pi.max}, detail::Shown{t.pi_searched.rms},
                     detail::Shown{t.pi_searched.max}, detail::Shown{t.bs.rms}, detail::Shown{t.bs.max},
                     detail::Shown{100.0 * t.improvement});
  return o;
}

std::string format_basesensor_json(const design::BaseSensorTuningResult& r, const runtime::BaseSensorGains<3>& joints) {
  nlohmann::ordered_json j;
  j["tasks"] = nlohmann::ordered_json::array();
  for (const auto& t : r.tasks)
    j["tasks"].push_back({{"name", t.name},
                          {"unit", t.unit},
                          {"pi_rms", detail::json_value(t.pi.rms)},
                          {"pi_max", detail::json_value(t.pi.max)},
                          {"pi_searched_rms", detail::json_value(t.pi_searched.rms)},
                          {"pi_searched_max", detail::json_value(t.pi_searched.max)},
                          {"bs_rms", detail::json_value(t.bs.rms)},
                          {"bs_max", detail::json_value(t.bs.max)},
                          {"improvement", detail::json_value(t.improvement)}});
  nlohmann::ordered_json per_joint = nlohmann::ordered_json::array();
  for (std::size_t i = 0; i < 3; ++i)
    per_joint.push_back({{"name", fmt::format("joint{}", i + 1)},
                         {"K_p", detail::json_value(joints.K_p[i])},
                         {"K_ff", detail::json_value(joints.K_ff[i])},
                         {"K_int", detail::json_value(joints.K_int[i])}});
  j["gains"] = {{"K_p", detail::json_value(r.gains.K_p)}, {"K_ff", detail::json_value(r.gains.K_ff)}, {"K_int", detail::json_value(r.gains.K_int)}, {"joints", per_joint}};
  j["pi"] = {{"k_p", detail::json_value(r.pi_rule.gains.k_p)},
             {"k_i", detail::json_value(r.pi_rule.gains.k_i)},
             {"onset_k_p", detail::json_value(r.pi_rule.critical.k_p)},
             {"onset_k_i", detail::json_value(r.pi_rule.critical.k_i)},
             {"found", r.pi_rule.found}};
  j["pi_searched"] = {{"k_p", detail::json_value(r.pi_searched.k_p)}, {"k_i", detail::json_value(r.pi_searched.k_i)}};
  j["rest"] = {{"moving_fraction", detail::json_value(r.rest_moving_fraction)}, {"oscillating", !r.rest_ok}};
  j["objective"] = detail::json_value(r.objective);
  j["evaluations"] = r.evaluations;
  return j.dump(2) + "\n";
}

}  // namespace loopsmith::report
