#include "loopsmith/io/gain_file.hpp"

#include <cmath>
#include <filesystem>
#include <complex>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "io/toml_util.hpp"
#include "loopsmith/error.hpp"
#include "loopsmith/io/atomic_file.hpp"
#include "loopsmith/io/basesensor_gains.hpp"

namespace loopsmith::io {

using model::Compensator;
using model::GainFile;
using model::GainFileJoint;

namespace {

std::string q(const std::string& s) { return nlohmann::json(s).dump(); }  // JSON escapes are TOML basic-string escapes

std::string arr(const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += fmt::format("{}{}", i ? ", " : "", v[i]);
  return s + "]";
}

std::string rule_name(runtime::IntegralRule r) {
  return r == runtime::IntegralRule::kTrapezoidal ? "trapezoidal" : "forward_euler";
}

}  // namespace

std::string format_gain_file(const GainFile& g) {
  std::string o =
      "# loopsmith gain file (man 5 loopsmith-files): the continuous design, the discrete form the\n"
      "# loop runs, the runtime settings, and the record of the design.\n"
      "format = \"loopsmith-gains\"\nversion = 1\n";
  if (g.fault_policy == runtime::FaultPolicy::kJoint || !g.base_sensor_gains.empty()) {
    o += "\n[arm]\n";
    if (g.fault_policy == runtime::FaultPolicy::kJoint) o += "fault_policy = \"joint\"\n";
    if (!g.base_sensor_gains.empty()) o += fmt::format("base_sensor_gains = {}\n", q(g.base_sensor_gains));
  }
  for (const auto& j : g.joints) {
    o += fmt::format("\n[[joint]]\nname = {}\nsample_rate_hz = {}\n", q(j.name), j.sample_rate_hz);
    const Compensator& c = j.compensator;
    o += "\n[joint.compensator]\n";
    if (!c.name.empty()) o += fmt::format("name = {}\n", q(c.name));
    if (c.form == Compensator::Form::kPaper) {
      o += fmt::format("gain = {}\nzeros_rad_s = {}\npoles_rad_s = {}\nki = {}\n", c.gain, arr(c.zeros_rad_s),
                       arr(c.poles_rad_s), c.ki);
    } else {
      o += fmt::format("num = {}\nden = {}\n", arr(c.tf.num().descending()), arr(c.tf.den().descending()));
    }
    const auto& d = j.discrete;
    o += fmt::format("\n[joint.discrete]\nmethod = \"{}\"\nprewarp_rad_s = {}\nsections = [\n", model::to_string(d.method),
                     d.prewarp_rad_s);
    for (const auto& s : d.sections) o += fmt::format("  [{}, {}, {}, {}, {}],\n", s.b0, s.b1, s.b2, s.a1, s.a2);
    o += fmt::format("]\nki = {}\nintegral_rule = \"{}\"\n", d.ki, rule_name(d.integral_rule));
    o += fmt::format(
        "\n[joint.runtime]\noutput_limit_counts = {}\nintegral_limit_counts = {}\nintegral_sign_change_factor = {}\n"
        "compute_delay_samples = {}\n",
        j.output_limit_counts, j.integral_limit_counts, j.integral_sign_change_factor, j.compute_delay_samples);
    // The rig's details, where they are not the Titan II's (12-bit DAC in counts, angles in radians, +-3.2 rad).
    if (j.dac_bits != runtime::kDacBitsDefault) o += fmt::format("dac_bits = {}\n", j.dac_bits);
    if (j.counts_per_unit != 1.0) o += fmt::format("counts_per_unit = {}\n", j.counts_per_unit);
    if (j.resolver_bits != 0) o += fmt::format("resolver_bits = {}\n", j.resolver_bits);
    if (j.position_min_rad != -3.2 || j.position_max_rad != 3.2)
      o += fmt::format("position_min_rad = {}\nposition_max_rad = {}\n", j.position_min_rad, j.position_max_rad);
    const auto& r = j.design;
    o += fmt::format(
        "\n[joint.design]\nplant_set = {}\nobjective = {}\nstiffness_counts_per_rad = {}\ngm_min_db = {}\n"
        "pm_min_deg = {}\ntheta_max_rad = {}\ndrive_limit_counts = {}\ndiscretization_max_gain_db = {}\n"
        "discretization_max_phase_deg = {}\ndiscretization_nyquist_gain_excess_db = {}\ndiscretization_nyquist_phase_deg = {}\n",
        q(r.plant_set), q(r.objective), r.stiffness_counts_per_rad, r.gm_min_db, r.pm_min_deg, r.theta_max_rad,
        r.drive_limit_counts, r.discretization_max_gain_db, r.discretization_max_phase_deg,
        r.discretization_nyquist_gain_excess_db, r.discretization_nyquist_phase_deg);
    for (const auto& p : r.plants)
      o += fmt::format(
          "\n[[joint.design.plant]]\nname = {}\ngain_margin_db = {}\nphase_margin_deg = {}\nms_db = {}\n"
          "w_gain_crossover_rad_s = {}\ndrive_peak_counts = {}\nclosed_loop_stable = {}\n",
          q(p.name), p.gain_margin_db, p.phase_margin_deg, p.ms_db, p.w_gain_crossover_rad_s, p.drive_peak_counts,
          p.closed_loop_stable ? "true" : "false");
  }
  return o;
}

namespace {

const toml::table& sub_table(const toml::table& t, std::string_view key, const std::string& source, int line,
                             const std::string& where) {
  const toml::node* n = t.get(key);
  if (!n || !n->is_table()) throw InputError(source, line, fmt::format("{} has no [{}] table", where, key));
  return *n->as_table();
}

std::string get_string(const toml::table& t, std::string_view key, const std::string& source, int line,
                       const std::string& where) {
  const toml::node* n = t.get(key);
  if (!n) throw InputError(source, line, fmt::format("{} has no `{}`", where, key));
  if (!n->is_string()) throw InputError(source, detail::line_of(*n), fmt::format("`{}` of {} must be a string", key, where));
  return n->as_string()->get();
}

// An integer key in [lo, hi] (or 0 when zero_is_off), the fallback when absent; a float (1.0),
// a boolean or a string is refused: these count bits, where 12.5 has no meaning.
int get_int_or(const toml::table& t, std::string_view key, int fallback, int lo, int hi, const std::string& source,
               const std::string& where, bool zero_is_off = false) {
  const toml::node* n = t.get(key);
  if (!n) return fallback;
  const auto* v = n->as_integer();
  if (!v || ((v->get() < lo || v->get() > hi) && !(zero_is_off && v->get() == 0)))
    throw InputError(source, detail::line_of(*n),
                     fmt::format("{}: `{}` must be an integer from {} to {}{}, not {}", where, key, lo, hi,
                                 zero_is_off ? " (or 0: off)" : "",
                                 v ? fmt::format("{}", v->get()) : "a " + detail::type_name(*n)));
  return static_cast<int>(v->get());
}

}  // namespace

GainFile parse_gain_file(std::string_view text, const std::string& source) {
  return detail::gain_file_from_table(detail::parse_toml(text, source), source);
}

GainFile detail::gain_file_from_table(const toml::table& root, const std::string& source) {
  if (const toml::node* f = root.get("format"); !f || !f->is_string() || f->as_string()->get() != "loopsmith-gains")
    throw InputError(source, f ? detail::line_of(*f) : 0, "not a gain file: `format = \"loopsmith-gains\"` is missing");
  const double version = detail::get_number(root, "version", source, 0, "the gain file");
  if (version != 1.0) throw InputError(source, detail::line_of(*root.get("version")), fmt::format("gain file version {} is not 1", version));
  detail::check_keys(root, {"format", "version", "arm", "joint"}, source, "the gain file");
  const toml::node* jn = root.get("joint");
  if (!jn || !jn->is_array_of_tables()) throw InputError(source, 0, "no [[joint]] table");
  GainFile g;
  if (const toml::node* an = root.get("arm")) {
    if (!an->is_table()) throw InputError(source, detail::line_of(*an), "`arm` must be a table ([arm])");
    const toml::table& at = *an->as_table();
    detail::check_keys(at, {"fault_policy", "base_sensor_gains"}, source, "[arm]");
    if (at.get("base_sensor_gains")) {
      g.base_sensor_gains = get_string(at, "base_sensor_gains", source, detail::line_of(at), "[arm]");
      g.base_sensor_gains_line = detail::line_of(*at.get("base_sensor_gains"));
      if (g.base_sensor_gains.empty())
        throw InputError(source, g.base_sensor_gains_line, "[arm] base_sensor_gains: an empty path");
    }
    if (at.get("fault_policy")) {
      const std::string p = get_string(at, "fault_policy", source, detail::line_of(at), "[arm]");
      if (p == "arm") g.fault_policy = runtime::FaultPolicy::kArm;
      else if (p == "joint") g.fault_policy = runtime::FaultPolicy::kJoint;
      else
        throw InputError(source, detail::line_of(*at.get("fault_policy")),
                         fmt::format("[arm] fault_policy `{}`: use \"arm\" (a joint's fault stops the whole arm) or "
                                     "\"joint\" (only that joint)",
                                     p));
    }
  }
  int index = 0;
  for (const toml::node& node : *jn->as_array()) {
    ++index;
    const toml::table& t = *node.as_table();
    GainFileJoint j;
    j.line = detail::line_of(node);
    std::string where = fmt::format("joint {}", index);
    if (!t.get("name")) throw InputError(source, j.line, fmt::format("{} has no `name`", where));
    j.name = detail::get_name(*t.get("name"), source, where);
    where = fmt::format("joint {} (\"{}\")", index, j.name);
    detail::check_keys(t, {"name", "sample_rate_hz", "compensator", "discrete", "runtime", "design"}, source, where);
    j.sample_rate_hz = detail::get_number(t, "sample_rate_hz", source, j.line, where);
    if (!(j.sample_rate_hz > 0.0))
      throw InputError(source, detail::line_of(*t.get("sample_rate_hz")), fmt::format("{}: sample_rate_hz must be positive", where));
    // The continuous design, read as a compensator file reads it.
    const toml::table& ct = sub_table(t, "compensator", source, j.line, where);
    j.compensator = detail::compensator_from_table(ct, source, where + " [compensator]");
    if (j.compensator.delay_s != 0.0)
      throw InputError(source, detail::line_of(*ct.get("delay_s")),
                       fmt::format("{} [compensator]: `delay_s` has no place in a gain file, whose loop runs its "
                                   "sections as they are: the computation's delay is [runtime] compute_delay_samples "
                                   "(0 or 1), a transport delay the plant set's delay_s",
                                   where));

    const toml::table& dt = sub_table(t, "discrete", source, j.line, where + ".");
    detail::check_keys(dt, {"method", "prewarp_rad_s", "sections", "ki", "integral_rule"}, source, where + " [discrete]");
    const std::string dwhere = where + " [discrete]";
    try {
      j.discrete.method = model::discretization_from_string(get_string(dt, "method", source, detail::line_of(dt), dwhere));
    } catch (const UsageError& e) {
      throw InputError(source, detail::line_of(*dt.get("method")), e.what());
    }
    j.discrete.prewarp_rad_s = detail::get_number_or(dt, "prewarp_rad_s", 0.0, source, dwhere);
    j.discrete.sample_time_s = 1.0 / j.sample_rate_hz;
    j.discrete.ki = detail::get_number_or(dt, "ki", 0.0, source, dwhere);
    const std::string rule = dt.get("integral_rule") ? get_string(dt, "integral_rule", source, 0, dwhere) : "trapezoidal";
    if (rule == "trapezoidal") {
      j.discrete.integral_rule = runtime::IntegralRule::kTrapezoidal;
    } else if (rule == "forward_euler") {
      j.discrete.integral_rule = runtime::IntegralRule::kForwardEuler;
    } else {
      throw InputError(source, detail::line_of(*dt.get("integral_rule")),
                       fmt::format("{}: integral_rule `{}`: use trapezoidal or forward_euler", dwhere, rule));
    }
    const toml::node* sn = dt.get("sections");
    if (!sn || !sn->is_array()) throw InputError(source, detail::line_of(dt), fmt::format("{} has no `sections` array", dwhere));
    int si = 0;
    for (const toml::node& s : *sn->as_array()) {
      ++si;
      const toml::array* a = s.as_array();
      if (!a || a->size() != 5)
        throw InputError(source, detail::line_of(s), fmt::format("{}: section {} must be [b0, b1, b2, a1, a2]", dwhere, si));
      double c[5];
      for (std::size_t k = 0; k < 5; ++k) {
        const toml::node* e = a->get(k);
        double v = NAN;
        if (e->is_floating_point()) v = e->as_floating_point()->get();
        if (e->is_integer()) v = static_cast<double>(e->as_integer()->get());
        if (!std::isfinite(v))
          throw InputError(source, detail::line_of(*e), fmt::format("{}: section {} holds a non-finite or non-numeric value", dwhere, si));
        c[k] = v;
      }
      // Poles of 1 + a1 q + a2 q^2, i.e. of z^2 + a1 z + a2, inside the unit circle.
      const std::complex<double> disc = std::sqrt(std::complex<double>(c[3] * c[3] - 4.0 * c[4], 0.0));
      const double r = std::max(std::abs((-c[3] + disc) / 2.0), std::abs((-c[3] - disc) / 2.0));
      if (!(r < 1.0))
        throw InputError(source, detail::line_of(s),
                         fmt::format("{}: section {} has a pole of modulus {:.6g}: the lead-lag sections must be stable "
                                     "(the integrator is the separate ki path)",
                                     dwhere, si, r));
      j.discrete.sections.push_back({c[0], c[1], c[2], c[3], c[4]});
    }
    if (j.discrete.sections.empty() || j.discrete.sections.size() > runtime::kMaxSections)
      throw InputError(source, detail::line_of(*sn),
                       fmt::format("{}: 1 to {} sections, not {}", dwhere, runtime::kMaxSections, j.discrete.sections.size()));

    const toml::table& rt = sub_table(t, "runtime", source, j.line, where);
    const std::string rwhere = where + " [runtime]";
    detail::check_keys(rt, {"output_limit_counts", "integral_limit_counts", "integral_sign_change_factor", "compute_delay_samples",
                            "dac_bits", "counts_per_unit", "resolver_bits", "position_min_rad", "position_max_rad"},
                       source, rwhere);
    j.dac_bits = get_int_or(rt, "dac_bits", runtime::kDacBitsDefault, runtime::kDacBitsMin, runtime::kDacBitsMax, source, rwhere);
    j.resolver_bits = get_int_or(rt, "resolver_bits", 0, runtime::kResolverBitsMin, runtime::kResolverBitsMax, source, rwhere,
                                 true);
    j.counts_per_unit = detail::get_number_or(rt, "counts_per_unit", 1.0, source, rwhere);
    if (!(j.counts_per_unit > 0.0 && std::isfinite(j.counts_per_unit)))
      throw InputError(source, detail::line_of(*rt.get("counts_per_unit")),
                       fmt::format("{}: counts_per_unit must be a positive number of DAC counts per unit of the "
                                   "compensator's output, not {}",
                                   rwhere, j.counts_per_unit));
    j.position_min_rad = detail::get_number_or(rt, "position_min_rad", -3.2, source, rwhere);
    j.position_max_rad = detail::get_number_or(rt, "position_max_rad", 3.2, source, rwhere);
    if (!(j.position_min_rad < j.position_max_rad) || !std::isfinite(j.position_min_rad) || !std::isfinite(j.position_max_rad))
      throw InputError(source, detail::line_of(rt),
                       fmt::format("{}: position_min_rad {} must be below position_max_rad {}, both finite", rwhere,
                                   j.position_min_rad, j.position_max_rad));
    if (const toml::node* cd = rt.get("compute_delay_samples")) {
      const auto* v = cd->as_integer();
      if (!v || (v->get() != 0 && v->get() != 1))
        throw InputError(source, detail::line_of(*cd),
                         fmt::format("{}: compute_delay_samples must be the integer 0 (the command computed from "
                                     "sample k is applied at k) or 1 (applied at k + 1), not {}",
                                     rwhere, v ? fmt::format("{}", v->get()) : "a " + detail::type_name(*cd)));
      j.compute_delay_samples = static_cast<int>(v->get());
    }
    j.output_limit_counts = detail::get_number(rt, "output_limit_counts", source, detail::line_of(rt), rwhere);
    j.integral_limit_counts = detail::get_number(rt, "integral_limit_counts", source, detail::line_of(rt), rwhere);
    j.integral_sign_change_factor = detail::get_number_or(rt, "integral_sign_change_factor", 0.0, source, rwhere);
    if (!(j.output_limit_counts > 0.0) || !(j.integral_limit_counts >= 0.0))
      throw InputError(source, detail::line_of(rt), fmt::format("{}: limits must be positive counts", rwhere));
    if (j.output_limit_counts > -runtime::dac_min_counts(j.dac_bits))
      throw InputError(source, detail::line_of(*rt.get("output_limit_counts")),
                       fmt::format("{}: output_limit_counts {} is beyond the {}-bit DAC's range (+-{} counts){}", rwhere,
                                   j.output_limit_counts, j.dac_bits, -runtime::dac_min_counts(j.dac_bits),
                                   rt.get("dac_bits") ? "" : "; a wider DAC is dac_bits"));
    if (!(j.integral_sign_change_factor >= 0.0 && j.integral_sign_change_factor <= 1.0))
      throw InputError(source, detail::line_of(rt), fmt::format("{}: integral_sign_change_factor must be in [0, 1]", rwhere));

    if (const toml::node* dn = t.get("design"); dn && dn->is_table()) {
      const toml::table& ds = *dn->as_table();
      detail::check_keys(ds, {"plant_set", "objective", "stiffness_counts_per_rad", "gm_min_db", "pm_min_deg", "theta_max_rad",
                              "drive_limit_counts", "discretization_max_gain_db", "discretization_max_phase_deg",
                              "discretization_nyquist_gain_excess_db", "discretization_nyquist_phase_deg", "plant"},
                         source, where + " [design]");
      auto str = [&](std::string_view k) {
        const toml::node* n = ds.get(k);
        return n && n->is_string() ? n->as_string()->get() : std::string();
      };
      auto num = [&](std::string_view k) { return detail::get_number_or(ds, k, 0.0, source, where + " [design]"); };
      j.design.plant_set = str("plant_set");
      j.design.objective = str("objective");
      j.design.stiffness_counts_per_rad = num("stiffness_counts_per_rad");
      j.design.gm_min_db = num("gm_min_db");
      j.design.pm_min_deg = num("pm_min_deg");
      j.design.theta_max_rad = num("theta_max_rad");
      j.design.drive_limit_counts = num("drive_limit_counts");
      j.design.discretization_max_gain_db = num("discretization_max_gain_db");
      j.design.discretization_max_phase_deg = num("discretization_max_phase_deg");
      j.design.discretization_nyquist_gain_excess_db = num("discretization_nyquist_gain_excess_db");
      j.design.discretization_nyquist_phase_deg = num("discretization_nyquist_phase_deg");
      if (const toml::node* pn = ds.get("plant"); pn && pn->is_array_of_tables())
        for (const toml::node& pp : *pn->as_array()) {
          const toml::table& pt = *pp.as_table();
          model::PlantFigures r;
          const toml::node* nn = pt.get("name");
          r.name = nn && nn->is_string() ? nn->as_string()->get() : "";
          auto pnum = [&](std::string_view k) { return detail::get_number_or(pt, k, 0.0, source, where + " [design.plant]"); };
          r.gain_margin_db = pnum("gain_margin_db");
          r.phase_margin_deg = pnum("phase_margin_deg");
          r.ms_db = pnum("ms_db");
          r.w_gain_crossover_rad_s = pnum("w_gain_crossover_rad_s");
          r.drive_peak_counts = pnum("drive_peak_counts");
          const toml::node* st = pt.get("closed_loop_stable");
          r.closed_loop_stable = st && st->is_boolean() && st->as_boolean()->get();
          j.design.plants.push_back(r);
        }
    }
    if (g.find(j.name)) throw InputError(source, j.line, fmt::format("two joints are named \"{}\"", j.name));
    g.joints.push_back(std::move(j));
  }
  return g;
}

GainFile read_gain_file(const std::string& path) { return parse_gain_file(read_file(path, kMaxTomlBytes), path); }

RunnableGains read_runnable_gains(const std::string& path) {
  const std::string text = read_file(path, kMaxTomlBytes);
  const toml::table root = detail::parse_toml(text, path);
  RunnableGains r;
  const toml::node* f = root.get("format");
  if (f && f->is_string() && f->as_string()->get() == "loopsmith-basesensor-gains") {
    r.base_sensor = parse_basesensor_gains(text, path);
    return r;
  }
  r.servo = detail::gain_file_from_table(root, path);  // which says what a servo gain file lacks
  if (!r.servo->base_sensor_gains.empty()) {
    // The base-sensor joints of the same arm, from the file the [arm] table names (relative to
    // this one's folder), at this file's rate.
    const std::filesystem::path ref(r.servo->base_sensor_gains);
    const std::string bs_path = ref.is_absolute() ? ref.string() : (std::filesystem::path(path).parent_path() / ref).string();
    if (!std::filesystem::exists(bs_path))
      throw InputError(path, r.servo->base_sensor_gains_line,
                       fmt::format("[arm] base_sensor_gains: {} does not exist", bs_path));
    r.base_sensor = read_basesensor_gains(bs_path);
    for (const auto& j : r.servo->joints)
      if (std::abs(j.sample_rate_hz * r.base_sensor->sample_time_s - 1.0) > 1e-9)
        throw InputError(path, j.line,
                         fmt::format("joint \"{}\" runs at {} Hz and the base-sensor joints of {} every {} s ({:.6g} Hz): "
                                     "one loop has one rate",
                                     j.name, j.sample_rate_hz, bs_path, r.base_sensor->sample_time_s,
                                     1.0 / r.base_sensor->sample_time_s));
  }
  return r;
}

}  // namespace loopsmith::io
