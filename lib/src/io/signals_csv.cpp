#include "loopsmith/io/signals_csv.hpp"

#include <fmt/format.h>

namespace loopsmith::io {
namespace {

std::string commented(const std::string& comment) {
  std::string out;
  std::size_t a = 0;
  while (a < comment.size()) {
    std::size_t b = comment.find('\n', a);
    if (b == std::string::npos) b = comment.size();
    out += "# " + comment.substr(a, b - a) + "\n";
    a = b + 1;
  }
  return out;
}

std::string csv_number(double v) { return fmt::format("{:.10g}", v == 0.0 ? 0.0 : v); }  // -0 written as 0

}  // namespace

std::string format_excitation_csv(const model::Excitation& e, const ExcitationProvenance& p) {
  const std::string what = p.kind == "stepped" ? fmt::format("stepped sine, {} steps {:g}..{:g} rad/s{}", p.steps,
                                                             p.w_min_rad_s, p.w_max_rad_s,
                                                             p.levels.empty() ? "" : fmt::format(", at levels {}", fmt::join(p.levels, ", ")))
                                               : fmt::format("logarithmic chirp {:g}..{:g} rad/s", p.w_min_rad_s,
                                                             p.w_max_rad_s);
  const std::string column = p.reference ? "r" : "u";
  std::string out = commented(fmt::format("{}, {:g} Hz, {:.6g} s, {}\nmade by: {}", what, p.sample_rate_hz,
                                          e.t.empty() ? 0.0 : e.t.back() + 1.0 / p.sample_rate_hz,
                                          p.reference ? "reference r [rad]" : "command u [counts]", p.made_by));
  out += e.w_rad_s.empty() ? fmt::format("t,{}\n", column) : fmt::format("t,{},w_rad_s\n", column);
  out.reserve(out.size() + e.t.size() * 40);
  for (std::size_t k = 0; k < e.t.size(); ++k) {
    out += csv_number(e.t[k]);
    out += ',';
    out += csv_number(e.u[k]);
    if (!e.w_rad_s.empty()) {
      out += ',';
      out += csv_number(e.w_rad_s[k]);
    }
    out += '\n';
  }
  return out;
}

std::string format_rig_log_csv(const model::RigLog& log, const RigLogProvenance& p) {
  std::string comment = fmt::format("rig log simulated from `{}` ({}), {:g} Hz\nmade by: {}", p.plant, p.plant_file,
                                    p.sample_rate_hz, p.made_by);
  if (!p.rig.empty()) comment += "\nrig: " + p.rig;
  const bool closed = !log.r.empty();
  std::string out = commented(comment);
  out += closed ? "t,u,y,r\n" : "t,u,y\n";
  out.reserve(out.size() + log.t.size() * 48);
  for (std::size_t k = 0; k < log.t.size(); ++k) {
    out += fmt::format("{:.10g},{:.0f},{:.10g}", log.t[k], log.u[k], log.y[k]);
    if (closed) out += fmt::format(",{:.10g}", log.r[k]);
    out += '\n';
  }
  return out;
}

}  // namespace loopsmith::io
