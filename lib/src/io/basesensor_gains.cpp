#include "loopsmith/runtime/hardware.hpp"
#include "loopsmith/io/basesensor_gains.hpp"

#include <cmath>
#include <fmt/format.h>

#include "loopsmith/error.hpp"
#include "loopsmith/io/atomic_file.hpp"
#include "toml_util.hpp"

namespace loopsmith::io {

using model::BaseSensorGainFile;

namespace {

// A gain's value at key: positive (K_int may be 0: the torque loop off) and at most kMaxGain, so
// that the controller's products stay finite for any error and wrench it can meet.
constexpr double kMaxGain = 1e9;

double gain(const toml::table& t, std::string_view key, bool zero_ok, const std::string& source, int line,
            const std::string& where) {
  const double v = detail::get_number(t, key, source, line, where);
  if (!(zero_ok ? v >= 0.0 : v > 0.0))
    throw InputError(source, detail::line_of(*t.get(key)),
                     fmt::format("{}: {} = {} must be {}", where, key, v, zero_ok ? "zero or positive" : "positive"));
  if (v > kMaxGain)
    throw InputError(source, detail::line_of(*t.get(key)), fmt::format("{}: {} = {} is above 1e9", where, key, v));
  return v;
}

}  // namespace

std::string format_basesensor_gains(const BaseSensorGainFile& g) {
  std::string o =
      "# loopsmith base-sensor gains: P + base-sensor control ([MFBS] Eqs. 8-9), written by tune-basesensor\n"
      "# K_p [Nm/rad], K_ff [counts/Nm], K_int [counts/(Nm s)]\n"
      "format = \"loopsmith-basesensor-gains\"\nversion = 1\n";
  o += fmt::format("sample_time_s = {}\nintegral_limit_counts = {}\noutput_limit_counts = {}\n", g.sample_time_s,
                   g.joints.integral_limit_counts, g.joints.output_limit_counts);
  o += fmt::format("\n[tuning]  # joint 3's, as tuned; the joints' below follow by inertia\nK_p = {}\nK_ff = {}\nK_int = {}\n",
                   g.tuning.K_p, g.tuning.K_ff, g.tuning.K_int);
  for (std::size_t i = 0; i < 3; ++i)
    o += fmt::format("\n[[joint]]\nname = \"joint{}\"\nK_p = {}\nK_ff = {}\nK_int = {}\n", i + 1, g.joints.K_p[i],
                     g.joints.K_ff[i], g.joints.K_int[i]);
  return o;
}

BaseSensorGainFile parse_basesensor_gains(std::string_view text, const std::string& source) {
  const toml::table root = detail::parse_toml(text, source);
  if (const toml::node* f = root.get("format");
      !f || !f->is_string() || f->as_string()->get() != "loopsmith-basesensor-gains")
    throw InputError(source, f ? detail::line_of(*f) : 0,
                     "not a base-sensor gain file: `format = \"loopsmith-basesensor-gains\"` is missing");
  const double version = detail::get_number(root, "version", source, 0, "the gain file");
  if (version != 1.0)
    throw InputError(source, detail::line_of(*root.get("version")), fmt::format("gain file version {} is not 1", version));
  detail::check_keys(root, {"format", "version", "sample_time_s", "integral_limit_counts", "output_limit_counts", "tuning", "joint"},
                     source, "the gain file");
  BaseSensorGainFile g;
  g.sample_time_s = detail::get_number(root, "sample_time_s", source, 0, "the gain file");
  if (!(g.sample_time_s > 0.0 && g.sample_time_s <= 1.0))
    throw InputError(source, detail::line_of(*root.get("sample_time_s")),
                     fmt::format("sample_time_s = {} must be in (0, 1] s", g.sample_time_s));
  for (auto [key, field] : {std::pair{"integral_limit_counts", &g.joints.integral_limit_counts},
                            std::pair{"output_limit_counts", &g.joints.output_limit_counts}}) {
    *field = detail::get_number_or(root, key, runtime::kDacMaxCounts, source, "the gain file");
    if (!(*field > 0.0))
      throw InputError(source, detail::line_of(*root.get(key)), fmt::format("{} = {} must be positive", key, *field));
  }
  const toml::node* tn = root.get("tuning");
  if (!tn || !tn->is_table()) throw InputError(source, 0, "the gain file has no [tuning] table");
  const toml::table& tt = *tn->as_table();
  const int tl = detail::line_of(*tn);
  detail::check_keys(tt, {"K_p", "K_ff", "K_int"}, source, "[tuning]");
  g.tuning = {gain(tt, "K_p", false, source, tl, "[tuning]"), gain(tt, "K_ff", false, source, tl, "[tuning]"),
              gain(tt, "K_int", true, source, tl, "[tuning]")};
  const toml::node* jn = root.get("joint");
  if (!jn || !jn->is_array_of_tables() || jn->as_array()->size() != 3)
    throw InputError(source, jn ? detail::line_of(*jn) : 0, "the gain file needs three [[joint]] tables");
  std::size_t i = 0;
  for (const toml::node& node : *jn->as_array()) {
    const toml::table& t = *node.as_table();
    const int line = detail::line_of(node);
    const std::string where = fmt::format("joint {}", i + 1);
    detail::check_keys(t, {"name", "K_p", "K_ff", "K_int"}, source, where);
    g.joints.K_p[i] = gain(t, "K_p", false, source, line, where);
    g.joints.K_ff[i] = gain(t, "K_ff", false, source, line, where);
    g.joints.K_int[i] = gain(t, "K_int", true, source, line, where);
    ++i;
  }
  return g;
}

BaseSensorGainFile read_basesensor_gains(const std::string& path) {
  return parse_basesensor_gains(read_file(path, kMaxTomlBytes), path);
}

}  // namespace loopsmith::io
