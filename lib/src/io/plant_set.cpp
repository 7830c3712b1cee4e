#include "loopsmith/io/plant_set.hpp"

#include <fmt/format.h>

#include <Eigen/Core>
#include <algorithm>
#include <exception>
#include <thread>
#include <unordered_map>
#include <cmath>
#include <nlohmann/json.hpp>

#include "detail/dense.hpp"
#include "io/toml_util.hpp"
#include "loopsmith/error.hpp"
#include "loopsmith/io/atomic_file.hpp"
#include "loopsmith/lti/zpk.hpp"

namespace loopsmith::io {

using model::Plant;
using model::PlantSet;
using model::FittedPlant;

lti::TransferFunction checked_transfer_function(const std::vector<double>& num, const std::vector<double>& den,
                                                const std::string& source, int line, const std::string& where) {
  if (den.front() == 0.0)
    throw InputError(source, line,
                     fmt::format("{}: the leading coefficient of `den` is 0 (coefficients are in descending "
                                 "powers of s; drop leading zeros)",
                                 where));
  if (num.size() == 1 && num.front() == 0.0)
    throw InputError(source, line,
                     fmt::format("{}: `num` is [0]: a transfer function that is zero everywhere (no input ever "
                                 "moves the joint)",
                                 where));
  if (num.front() == 0.0 && num.size() > 1)
    throw InputError(source, line,
                     fmt::format("{}: the leading coefficient of `num` is 0 (coefficients are in descending "
                                 "powers of s; drop leading zeros)",
                                 where));
  const auto n = lti::Polynomial::from_descending(num);
  const auto d = lti::Polynomial::from_descending(den);
  if (d.degree() > lti::kMaxDegree)
    throw InputError(source, line,
                     fmt::format("{}: degree {} is over the limit of {} (the numerics are tested and timed to it; "
                                 "reduce the model, e.g. by balanced truncation)",
                                 where, d.degree(), lti::kMaxDegree));
  if (n.degree() > d.degree())
    throw InputError(source, line,
                     fmt::format("{}: improper transfer function: numerator degree {} exceeds denominator "
                                 "degree {}",
                                 where, n.degree(), d.degree()));
  return {n, d};
}

namespace {

// Two plants of one name make every report and check ambiguous (which "plant 2" failed?), and
// --plant-name could not pick one: refused, naming both lines.
void check_unique_names(const PlantSet& set, const std::string& source) {
  std::unordered_map<std::string, int> seen;
  seen.reserve(set.plants.size());
  for (const Plant& p : set.plants) {
    const auto [it, fresh] = seen.emplace(p.name, p.line);
    if (!fresh)
      throw InputError(source, p.line,
                       fmt::format("a second plant named \"{}\" (the first is at line {}): names must be unique", p.name,
                                   it->second));
  }
}

// [plant.covariance] (parameters, matrix) or, for a hand-written plant, [plant.stddev] num and den.
void read_uncertainty(const toml::table& t, Plant& p, std::size_t n_num, std::size_t n_den, const std::string& source,
                      const std::string& where) {
  const toml::node* cn = t.get("covariance");
  const toml::node* sn = t.get("stddev");
  if (cn) {
    const std::string cw = where + " [covariance]";
    if (!cn->is_table()) throw InputError(source, detail::line_of(*cn), fmt::format("{} must be a table", cw));
    const toml::table& ct = *cn->as_table();
    detail::check_keys(ct, {"parameters", "matrix"}, source, cw);
    const toml::node* pn = ct.get("parameters");
    const toml::node* mn = ct.get("matrix");
    if (!pn || !pn->is_array() || !mn || !mn->is_array())
      throw InputError(source, detail::line_of(ct), fmt::format("{} needs `parameters` (names) and `matrix` (rows)", cw));
    model::PlantUncertainty u;
    for (const toml::node& e : *pn->as_array()) {
      const auto* str = e.as_string();
      std::string name = str ? str->get() : std::string();
      model::PlantUncertainty::Coefficient c;
      std::size_t used = 0;
      long idx = -1;
      const bool is_num = name.rfind("num[", 0) == 0, is_den = name.rfind("den[", 0) == 0;
      if ((is_num || is_den) && name.size() > 5 && name.back() == ']') {
        try {
          idx = std::stol(name.substr(4, name.size() - 5), &used);
        } catch (const std::exception&) {
          idx = -1;
        }
        if (used != name.size() - 5) idx = -1;
      }
      c.numerator = is_num;
      if (idx < 0 || static_cast<std::size_t>(idx) >= (is_num ? n_num : n_den))
        throw InputError(source, detail::line_of(e),
                         fmt::format("{}: parameter {:?} is not a coefficient of this plant (num[0]..num[{}], den[0]..den[{}], "
                                     "indexed in the descending order they are written)",
                                     cw, name, n_num - 1, n_den - 1));
      c.index = static_cast<std::size_t>(idx);
      for (std::size_t k = 0; k < u.parameters.size(); ++k)
        if (u.parameters[k].numerator == c.numerator && u.parameters[k].index == c.index)
          throw InputError(source, detail::line_of(e), fmt::format("{}: parameter {:?} named twice", cw, name));
      u.parameters.push_back(c);
    }
    const std::size_t n = u.parameters.size();
    const toml::array& rows = *mn->as_array();
    if (n == 0 || rows.size() != n)
      throw InputError(source, detail::line_of(*mn), fmt::format("{}: `matrix` has {} rows for {} parameters", cw, rows.size(), n));
    for (const toml::node& r : rows) {
      const toml::array* ra = r.as_array();
      if (!ra || ra->size() != n)
        throw InputError(source, detail::line_of(r), fmt::format("{}: each row of `matrix` holds {} numbers", cw, n));
      for (const toml::node& x : *ra) {
        double v = NAN;
        if (x.is_floating_point()) v = x.as_floating_point()->get();
        if (x.is_integer()) v = static_cast<double>(x.as_integer()->get());
        if (!std::isfinite(v)) throw InputError(source, detail::line_of(x), fmt::format("{}: a matrix entry is not a finite number", cw));
        u.covariance.push_back(v);
      }
    }
    // Symmetric to rounding, and positive semidefinite (a covariance): checked by its eigenvalues.
    Eigen::MatrixXd C = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
        u.covariance.data(), static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
    const double scale = C.cwiseAbs().maxCoeff();
    if (!((C - C.transpose()).cwiseAbs().maxCoeff() <= 1e-9 * scale))
      throw InputError(source, detail::line_of(*mn), fmt::format("{}: `matrix` is not symmetric", cw));
    const Eigen::VectorXd ev = loopsmith::detail::dense::symmetric_eigen(0.5 * (C + C.transpose())).values;
    if (!(ev.minCoeff() >= -1e-9 * std::max(scale, 1e-300)))
      throw InputError(source, detail::line_of(*mn),
                       fmt::format("{}: `matrix` has an eigenvalue {:.3g}: not a covariance (positive semidefinite)", cw,
                                   ev.minCoeff()));
    p.uncertainty = std::move(u);
    return;
  }
  if (!sn) return;
  const std::string sw = where + " [stddev]";
  if (!sn->is_table()) throw InputError(source, detail::line_of(*sn), fmt::format("{} must be a table", sw));
  const toml::table& st = *sn->as_table();
  detail::check_keys(st, {"num", "den", "velocity_gain", "wn_rad_s", "zeta", "bias_counts", "y0_rad", "deadzone_counts"}, source, sw);
  if (t.get("fit")) {
    // fit-plant's record: marginal deviations of correlated coefficients, not an uncertainty to
    // sample from independently.
    p.uncertainty_refused = fmt::format("{} was written by fit-plant without [covariance]: its [stddev] are marginal "
                                        "deviations of correlated coefficients; refit it for the covariance",
                                        where);
    return;
  }
  model::PlantUncertainty u;
  u.independent = true;
  for (const char* key : {"num", "den"}) {
    if (!st.get(key)) continue;
    const auto v = detail::get_number_array(st, key, source, detail::line_of(st), sw, false);
    const std::size_t want = key[0] == 'n' ? n_num : n_den;
    if (v.size() != want)
      throw InputError(source, detail::line_of(*st.get(key)),
                       fmt::format("{}: `{}` holds {} deviations for {} coefficients", sw, key, v.size(), want));
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (!(v[i] >= 0.0 && std::isfinite(v[i])))
        throw InputError(source, detail::line_of(*st.get(key)), fmt::format("{}: `{}` holds a deviation that is not >= 0", sw, key));
      if (v[i] > 0.0) u.parameters.push_back({key[0] == 'n', i}), u.covariance.push_back(v[i] * v[i]);
    }
  }
  if (u.parameters.empty()) return;
  // Diagonal: the variances at their places.
  const std::size_t n = u.parameters.size();
  std::vector<double> C(n * n, 0.0);
  for (std::size_t i = 0; i < n; ++i) C[i * n + i] = u.covariance[i];
  u.covariance = std::move(C);
  p.uncertainty = std::move(u);
}

// One piece of a plant set: its plants are numbered from index_base + 1 and its line numbers
// are shifted by line_base (so that messages name the lines of the whole file).
struct Piece {
  PlantSet set;
  std::vector<char> default_name;  // the plant had no `name` and got "plant N"
};

Piece parse_piece(std::string_view text, const std::string& source, int index_base, int line_base,
                  bool allow_empty) {
  Piece piece;
  toml::table root;
  try {
    root = detail::parse_toml(text, source);
  } catch (const InputError& e) {
    throw InputError(e.file(), e.line() > 0 ? e.line() + line_base : 0, e.message());
  }
  PlantSet& set = piece.set;
  set.source = source;
  try {
    detail::check_keys(root, {"plant"}, source, "the plant set");
  } catch (const InputError& e) {
    throw InputError(e.file(), e.line() > 0 ? e.line() + line_base : 0, e.message());
  }
  const toml::node* pn = root.get("plant");
  if (!pn && allow_empty) return piece;
  if (!pn) throw InputError(source, 0, "no [[plant]] table: a plant set holds one [[plant]] per plant");
  const toml::array* arr = pn->as_array();
  if (!arr || !arr->is_array_of_tables())
    throw InputError(source, detail::line_of(*pn), "`plant` must be an array of tables, written [[plant]]");
  int index = index_base;
  try {
  for (const toml::node& node : *arr) {
    ++index;
    const toml::table& t = *node.as_table();
    Plant p;
    p.line = detail::line_of(node);
    std::string where = fmt::format("plant {}", index);
    // What fit-plant writes beside num and den (poles, velocity_gain, wn_rad_s, zeta, [fit]) is
    // a record of the fit: accepted, not read. [covariance] and [stddev] are what is known of
    // the coefficients (read_uncertainty).
    detail::check_keys(t, {"name", "num", "den", "delay_s", "reference_poles", "poles", "velocity_gain", "wn_rad_s", "zeta", "fit",
                           "stddev", "covariance", "conditions", "friction"},
                       source, where);
    if (const toml::node* nn = t.get("name")) {
      p.name = detail::get_name(*nn, source, where);
      where = fmt::format("plant {} (\"{}\")", index, p.name);
    } else {
      p.name = fmt::format("plant {}", index);
    }
    piece.default_name.push_back(t.get("name") == nullptr);
    const auto num = detail::get_number_array(t, "num", source, p.line, where, false);
    const auto den = detail::get_number_array(t, "den", source, p.line, where, false);
    const toml::node* den_node = t.get("den");
    p.tf = checked_transfer_function(num, den, source, detail::line_of(*den_node), where);
    p.delay_s = detail::get_delay(t, source, where);
    read_uncertainty(t, p, num.size(), den.size(), source, where);
    if (const toml::node* fn = t.get("friction")) {
      const std::string fw = where + " [friction]";
      if (!fn->is_table()) throw InputError(source, detail::line_of(*fn), fmt::format("{} must be a table", fw));
      const toml::table& ft = *fn->as_table();
      detail::check_keys(ft, {"coulomb_deflection_rad", "stiction_ratio", "coulomb_deflection_rad_stddev", "stiction_ratio_stddev"},
                         source, fw);
      model::PlantFriction f;
      f.coulomb_deflection_rad = detail::get_number(ft, "coulomb_deflection_rad", source, detail::line_of(ft), fw);
      f.stiction_ratio = detail::get_number(ft, "stiction_ratio", source, detail::line_of(ft), fw);
      if (!(f.coulomb_deflection_rad > 0.0 && std::isfinite(f.coulomb_deflection_rad)))
        throw InputError(source, detail::line_of(*ft.get("coulomb_deflection_rad")),
                         fmt::format("{}: coulomb_deflection_rad {} must be a positive angle in rad", fw, f.coulomb_deflection_rad));
      if (!(f.stiction_ratio >= 1.0 && std::isfinite(f.stiction_ratio)))
        throw InputError(source, detail::line_of(*ft.get("stiction_ratio")),
                         fmt::format("{}: stiction_ratio {} must be at least 1 (stiction is at least the Coulomb friction)", fw,
                                     f.stiction_ratio));
      for (auto [key, dst] : {std::pair{"coulomb_deflection_rad_stddev", &f.coulomb_deflection_stddev},
                              std::pair{"stiction_ratio_stddev", &f.stiction_ratio_stddev}})
        if (ft.get(key)) {
          *dst = detail::get_number(ft, key, source, detail::line_of(ft), fw);
          if (!(*dst >= 0.0 && std::isfinite(*dst)))
            throw InputError(source, detail::line_of(*ft.get(key)), fmt::format("{}: {} must be >= 0", fw, key));
        }
      p.friction = f;
    }
    if (const toml::node* cn = t.get("conditions")) {
      // Named groups: every value a name (a string), so that "2" and 2 are not two postures.
      if (!cn->is_table()) throw InputError(source, detail::line_of(*cn), fmt::format("{} [conditions] must be a table", where));
      for (const auto& [k, v] : *cn->as_table()) {
        if (!v.is_string() || v.as_string()->get().empty())
          throw InputError(source, detail::line_of(v),
                           fmt::format("{} [conditions]: `{}` must be a name in quotes (posture = \"2\", temperature = "
                                       "\"cold\"), not a {}",
                                       where, k.str(), v.is_string() ? "empty string" : detail::type_name(v)));
        p.conditions.emplace_back(std::string(k.str()), v.as_string()->get());
      }
    }
    if (const toml::node* rp = t.get("reference_poles")) {
      const toml::array* ra = rp->as_array();
      if (!ra) throw InputError(source, detail::line_of(*rp), fmt::format("`reference_poles` of {} must be an array", where));
      for (const toml::node& e : *ra) {
        const toml::array* pair = e.as_array();
        auto num_at = [&](std::size_t i) {
          const toml::node* x = pair->get(i);
          if (x->is_integer()) return static_cast<double>(x->as_integer()->get());
          if (x->is_floating_point()) return x->as_floating_point()->get();
          throw InputError(source, detail::line_of(*x), "a reference pole must be [re, im] numbers");
        };
        if (!pair || pair->size() != 2)
          throw InputError(source, detail::line_of(e), "a reference pole must be [re, im]");
        p.reference_poles.emplace_back(num_at(0), num_at(1));
      }
    }
    p.line += line_base;
    set.plants.push_back(std::move(p));
  }
  } catch (const InputError& e) {
    if (line_base == 0) throw;
    throw InputError(e.file(), e.line() > 0 ? e.line() + line_base : 0, e.message());
  }
  return piece;
}

}  // namespace

PlantSet parse_plant_set(std::string_view text, const std::string& source) {
  // toml++ reads some 8 MB/s; a large set (100,000 plants is 9 MB) is split at `[[plant]]`
  // lines into pieces parsed on their own threads. A piece that fails sends the whole text
  // through the one-piece path, so that what is reported is what a plain parse reports.
  constexpr std::size_t kPieceBytes = 1 << 20;
  const unsigned threads = std::max(1u, std::min(8u, std::thread::hardware_concurrency()));
  if (text.size() >= 2 * kPieceBytes && threads > 1) {
    std::vector<std::size_t> cuts{0};
    const std::size_t step = text.size() / threads;
    for (unsigned k = 1; k < threads; ++k) {
      std::size_t pos = text.find("\n[[plant]]\n", std::max(cuts.back(), k * step));
      if (pos == std::string_view::npos) break;
      cuts.push_back(pos + 1);
    }
    cuts.push_back(text.size());
    if (cuts.size() > 2) {
      std::vector<int> line_base(cuts.size() - 1, 0);
      for (std::size_t i = 1; i + 1 < cuts.size(); ++i)
        line_base[i] = line_base[i - 1] +
                       static_cast<int>(std::count(text.begin() + static_cast<std::ptrdiff_t>(cuts[i - 1]),
                                                   text.begin() + static_cast<std::ptrdiff_t>(cuts[i]), '\n'));
      std::vector<Piece> parts(cuts.size() - 1);
      std::vector<std::exception_ptr> errors(parts.size());
      // Plant numbers ("plant N" names) are known only after a piece is read: name them later.
      std::vector<std::thread> pool;
      for (std::size_t i = 0; i < parts.size(); ++i)
        pool.emplace_back([&, i] {
          try {
            parts[i] = parse_piece(text.substr(cuts[i], cuts[i + 1] - cuts[i]), source, 0, line_base[i], i > 0);
          } catch (...) {
            errors[i] = std::current_exception();
          }
        });
      for (auto& t : pool) t.join();
      bool ok = true;
      for (const auto& e : errors) ok = ok && !e;
      if (ok) {
        PlantSet set;
        set.source = source;
        std::size_t n = 0;
        for (const auto& p : parts) n += p.set.plants.size();
        set.plants.reserve(n);
        int index = 0;
        for (auto& part : parts) {
          for (std::size_t k = 0; k < part.set.plants.size(); ++k) {
            ++index;
            Plant& p = part.set.plants[k];
            if (part.default_name[k]) p.name = fmt::format("plant {}", index);  // renumber in the whole set
            set.plants.push_back(std::move(p));
          }
        }
        if (set.plants.empty()) throw InputError(source, 0, "the plant set is empty");
        check_unique_names(set, source);
        return set;
      }
    }
  }
  PlantSet set = std::move(parse_piece(text, source, 0, 0, false).set);
  if (set.plants.empty()) throw InputError(source, 0, "the plant set is empty");
  check_unique_names(set, source);
  return set;
}


PlantSet read_plant_set(const std::string& path) { return parse_plant_set(read_file(path, kMaxTomlBytes), path); }

std::vector<Plant> read_plant_sets(const std::vector<std::string>& paths) {
  std::vector<Plant> plants;
  for (const auto& f : paths) {
    PlantSet s = read_plant_set(f);
    for (auto& p : s.plants) plants.push_back(std::move(p));
  }
  return plants;
}

namespace {
std::string array_of(const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += fmt::format("{}{}", i ? ", " : "", v[i]);
  return s + "]";
}
}  // namespace

std::string format_plant_set(const PlantSet& set) {
  std::string out;
  for (const Plant& p : set.plants) {
    out += fmt::format("[[plant]]\nname = \"{}\"\nnum = {}\nden = {}\n", p.name, array_of(p.tf.num().descending()),
                       array_of(p.tf.den().descending()));
    if (p.delay_s != 0.0) out += fmt::format("delay_s = {}\n", p.delay_s);
    if (!p.reference_poles.empty()) {
      out += "reference_poles = [";
      for (std::size_t i = 0; i < p.reference_poles.size(); ++i)
        out += fmt::format("{}[{}, {}]", i ? ", " : "", p.reference_poles[i].real(), p.reference_poles[i].imag());
      out += "]\n";
    }
    out += "\n";
  }
  return out;
}

namespace {

// Fitted values with twelve digits; standard deviations with six: more than they know.
std::string num(double v) { return std::isfinite(v) ? fmt::format("{:.12g}", v) : "nan"; }
std::string sd(double v) { return std::isfinite(v) ? fmt::format("{:.6g}", v) : "nan"; }

std::string array(const std::vector<double>& v, std::string (*f)(double)) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + f(v[i]);
  return s + "]";
}

std::string quoted(const std::string& s) { return nlohmann::json(s).dump(); }  // JSON escapes are TOML's

}  // namespace

std::string format_fitted_plant_set(const std::vector<model::FittedPlant>& plants) {
  std::string out = "# Plant set fitted by fit-plant: position [rad] over command [counts].\n\n";
  for (const auto& p : plants) {
    const auto& f = p.fit;
    out += fmt::format("[[plant]]\nname = {}\nnum = {}\nden = {}\npoles = [", quoted(p.name),
                       array(f.tf.num().descending(), num), array(f.tf.den().descending(), num));
    const auto poles = model::sorted_poles(f);
    for (std::size_t i = 0; i < poles.size(); ++i)
      out += fmt::format("{}[{}, {}]", i ? ", " : "", num(poles[i].real()), num(poles[i].imag()));
    out += fmt::format("]\nvelocity_gain = {}\n", num(f.velocity_gain));
    if (std::isfinite(f.wn_rad_s)) out += fmt::format("wn_rad_s = {}\nzeta = {}\n", num(f.wn_rad_s), num(f.zeta));
    out += fmt::format("\n[plant.fit]\nsource = {}\nmethod = {}\ndomain = {}\nsample_rate_hz = {}\npoints = {}\n"
                       "iterations = {}\nmag_error_db = {}\nphase_error_deg = {}\n",
                       quoted(p.source), quoted(p.frf.method), quoted(f.domain), num(p.sample_rate_hz), f.points,
                       f.iterations, num(f.mag_error_db), num(f.phase_error_deg));
    if (f.domain == "time")
      out += fmt::format("nrmse_fit_percent = {}\nbias_counts = {}\ny0_rad = {}\n", num(f.nrmse_fit_percent),
                         num(f.bias_counts), num(f.y0_rad));
    if (std::isfinite(f.deadzone_counts)) out += fmt::format("deadzone_counts = {}\n", num(f.deadzone_counts));
    if (p.clipped_fraction > 0) out += fmt::format("clipped_fraction = {}\n", num(p.clipped_fraction));
    if (!f.theta_covariance.empty()) {
      // The covariance of the fitted coefficients (num, then den without its fixed 1 and the
      // integrators' zeros): what an interval is computed from. Ten digits: four more than a
      // deviation is known to, few enough that every build prints the same.
      const std::size_t n = f.theta.size(), n_num = static_cast<std::size_t>(f.tf.num().degree() + 1);
      out += "\n[plant.covariance]\nparameters = [";
      for (std::size_t i = 0; i < n; ++i)
        out += fmt::format("{}\"{}[{}]\"", i ? ", " : "", i < n_num ? "num" : "den", i < n_num ? i : i - n_num);
      out += "]\nmatrix = [\n";
      for (std::size_t i = 0; i < n; ++i) {
        out += "  [";
        for (std::size_t k = 0; k < n; ++k) out += fmt::format("{}{:.10g}", k ? ", " : "", f.theta_covariance[i * n + k]);
        out += "],\n";
      }
      out += "]\n";
    }
    const auto [sn, sden] = model::coefficient_stddev(p.fit);
    out += fmt::format("\n[plant.stddev]\nnum = {}\nden = {}\nvelocity_gain = {}\n", array(sn, sd), array(sden, sd),
                       sd(f.velocity_gain_stddev));
    if (std::isfinite(f.wn_rad_s)) out += fmt::format("wn_rad_s = {}\nzeta = {}\n", sd(f.wn_stddev), sd(f.zeta_stddev));
    if (f.domain == "time") out += fmt::format("bias_counts = {}\ny0_rad = {}\n", sd(f.bias_stddev), sd(f.y0_stddev));
    if (std::isfinite(f.deadzone_counts)) out += fmt::format("deadzone_counts = {}\n", sd(f.deadzone_stddev));
    if (const auto& h = f.hydraulic)
      // Read by no tool (the plant is its linearization): what the fit found, for the engineer.
      out += fmt::format("\n# The hydraulic joint this plant linearizes (fit-plant --hydraulic), over its inertia: the leakage "
                         "{:.4g} of the damping,\n# supply pressure {:.6g} rad/s^2, Coulomb friction {:.6g} rad/s^2, stiction "
                         "{:.6g} rad/s^2.\n",
                         h->leakage_share, h->supply_acceleration, h->coulomb_acceleration, h->stiction_acceleration);
    if (const auto& b = f.bootstrap)
      // Where the deviations above and below came from (read by no tool).
      out += fmt::format("\n# Standard deviations from {} refits of logs simulated from this fit (fit-plant --bootstrap: "
                         "noise {:.4g} mrad, counts of {:.4g} mrad),\n# not from the curvature (which gave d {:.3g} rad, "
                         "r {:.3g}).\n",
                         b->replicates, b->noise_rad * 1e3, b->count_rad * 1e3, b->coulomb_deflection_curvature_stddev,
                         b->stiction_ratio_curvature_stddev);
    if (f.friction)
      // What read_plant_set reads back, and df-limitcycle analyses the plant with.
      out += fmt::format("\n[plant.friction]\ncoulomb_deflection_rad = {}\nstiction_ratio = {}\ncoulomb_deflection_rad_stddev = {}\n"
                         "stiction_ratio_stddev = {}\n",
                         num(f.friction->coulomb_deflection_rad), num(f.friction->stiction_ratio),
                         sd(f.friction->coulomb_deflection_stddev), sd(f.friction->stiction_ratio_stddev));
    out += "\n";
  }
  return out;
}

}  // namespace loopsmith::io
