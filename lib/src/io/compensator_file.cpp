#include "loopsmith/io/compensator_file.hpp"

#include <filesystem>
#include <fmt/format.h>

#include "io/toml_util.hpp"
#include "loopsmith/model/gains.hpp"
#include "loopsmith/error.hpp"
#include "loopsmith/lti/zpk.hpp"
#include "loopsmith/io/atomic_file.hpp"
#include "loopsmith/io/gain_file.hpp"
#include "loopsmith/io/plant_set.hpp"

namespace loopsmith::io {

using model::Compensator;

model::Compensator detail::compensator_from_table(const toml::table& table, const std::string& source, const std::string& where) {
  const toml::table* t = &table;
  Compensator c;
  c.line = detail::line_of(table);
  if (const toml::node* nn = t->get("name")) {
    c.name = detail::get_name(*nn, source, where);
  }
  detail::check_keys(*t, {"name", "gain", "zeros_rad_s", "poles_rad_s", "ki", "num", "den", "delay_s"}, source, where);
  c.delay_s = detail::get_delay(*t, source, where);
  const bool paper = detail::has(*t, "gain") || detail::has(*t, "zeros_rad_s") || detail::has(*t, "poles_rad_s") ||
                     detail::has(*t, "ki");
  const bool poly = detail::has(*t, "num") || detail::has(*t, "den");
  if (paper && poly)
    throw InputError(source, c.line,
                     where + " mixes the two forms: give either gain/zeros_rad_s/poles_rad_s/ki or num/den");
  if (poly) {
    c.form = Compensator::Form::kPolynomial;
    const auto num = detail::get_number_array(*t, "num", source, c.line, where, false);
    const auto den = detail::get_number_array(*t, "den", source, c.line, where, false);
    c.tf = checked_transfer_function(num, den, source, detail::line_of(*t->get("den")), where);
    return c;
  }
  if (!paper)
    throw InputError(source, c.line,
                     where + " is empty: give gain, zeros_rad_s, poles_rad_s, ki (the paper's form) or num/den");
  c.form = Compensator::Form::kPaper;
  c.gain = detail::get_number(*t, "gain", source, c.line, where);
  c.zeros_rad_s = detail::has(*t, "zeros_rad_s")
                      ? detail::get_number_array(*t, "zeros_rad_s", source, c.line, where, true)
                      : std::vector<double>{};
  c.poles_rad_s = detail::has(*t, "poles_rad_s")
                      ? detail::get_number_array(*t, "poles_rad_s", source, c.line, where, true)
                      : std::vector<double>{};
  c.ki = detail::get_number_or(*t, "ki", 0.0, source, where);
  auto check_corners = [&](const std::vector<double>& v, const char* key) {
    for (double x : v)
      if (x <= 0.0)
        throw InputError(source, detail::line_of(*t->get(key)),
                         fmt::format("`{}` of {} holds {}: corner frequencies must be positive (rad/s)",
                                     key, where, x));
  };
  check_corners(c.zeros_rad_s, "zeros_rad_s");
  check_corners(c.poles_rad_s, "poles_rad_s");
  if (c.poles_rad_s.size() + (c.ki != 0.0 ? 1 : 0) > static_cast<std::size_t>(lti::kMaxDegree))
    throw InputError(source, c.line,
                     fmt::format("{}: {} poles{} are over the limit of degree {} (the numerics are tested and "
                                 "timed to it)",
                                 where, c.poles_rad_s.size(), c.ki != 0.0 ? " and the integral" : "", lti::kMaxDegree));
  if (c.zeros_rad_s.size() > c.poles_rad_s.size())
    throw InputError(source, c.line,
                     fmt::format("{}: improper: {} zeros over {} poles (a proper compensator has no more "
                                 "zeros than poles)",
                                 where, c.zeros_rad_s.size(), c.poles_rad_s.size()));
  c.tf = lti::TransferFunction::from_compensator_form(c.gain, c.zeros_rad_s, c.poles_rad_s, c.ki);
  return c;
}

model::Compensator parse_compensator(std::string_view text, const std::string& source) {
  const toml::table root = detail::parse_toml(text, source);
  if (const toml::node* cn = root.get("compensator")) {
    detail::check_keys(root, {"compensator"}, source, "the compensator file");
    const toml::table* t = cn->as_table();
    if (!t) throw InputError(source, detail::line_of(*cn), "`compensator` must be a table, written [compensator]");
    return detail::compensator_from_table(*t, source, "[compensator]");
  }
  // A gain file is a compensator file too: its (first) joint's continuous design.
  if (const toml::node* jn = root.get("joint"); jn && jn->is_array_of_tables() && !jn->as_array()->empty()) {
    const toml::table& j = *jn->as_array()->get(0)->as_table();
    if (const toml::node* cn = j.get("compensator"); cn && cn->is_table())
      return detail::compensator_from_table(*cn->as_table(), source, "[joint.compensator]");
  }
  throw InputError(source, 0, "no [compensator] table");
}

model::Compensator read_compensator(const std::string& path) { return parse_compensator(read_file(path, kMaxTomlBytes), path); }

double LoopCompensator::loop_delay_s(double sample_rate_hz) const {
  return continuous.delay_s + (sample_rate_hz > 0.0 ? compute_delay_samples / sample_rate_hz : 0.0);
}

LoopCompensator read_loop_compensator(const std::string& path, const std::string& joint) {
  const std::string text = read_file(path, kMaxTomlBytes);
  const toml::table root = detail::parse_toml(text, path);
  LoopCompensator lc;
  if (!root.contains("format") && !root.contains("joint")) {
    lc.continuous = parse_compensator(text, path);
    lc.name = lc.continuous.name.empty() ? std::filesystem::path(path).stem().string() : lc.continuous.name;
    return lc;
  }
  const model::GainFile g = detail::gain_file_from_table(root, path);  // the table read once
  for (const auto& j : g.joints) lc.joints.push_back(j.name);
  const model::GainFileJoint* j = nullptr;
  if (!joint.empty()) {
    j = g.find(joint);
    if (!j) throw InputError(path, 0, fmt::format("no joint '{}' (the file's joints: {})", joint, fmt::join(lc.joints, ", ")));
  } else if (g.joints.size() == 1) {
    j = &g.joints[0];
  } else {
    throw InputError(path, 0, fmt::format("holds {} joints ({}): which one is to be checked must be named with "
                                          "`LoopCompensator::joint`",
                                          g.joints.size(), fmt::join(lc.joints, ", ")));
  }
  lc.continuous = j->compensator;
  lc.discrete = j->discrete;
  lc.servo = model::servo_rules(*j);
  lc.sample_rate_hz = j->sample_rate_hz;
  lc.compute_delay_samples = j->compute_delay_samples;
  lc.resolver_bits = j->resolver_bits;
  lc.counts_per_unit = j->counts_per_unit;
  lc.joint = j->name;
  lc.name = j->name;
  return lc;
}

}  // namespace loopsmith::io
