#include "report/json.hpp"
#include "report/shown.hpp"
#include "loopsmith/report/ident_report.hpp"

#include "loopsmith/units.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>
#include <numbers>
#include <set>

#include "loopsmith/ident/fit.hpp"
#include "loopsmith/io/svg.hpp"

namespace loopsmith::report {

using io::LineStyle;
using io::PlotAxis;
using io::SvgPlot;
using io::palette;
using io::xml_escape;
namespace {


std::string jnum(double v) { return detail::json_number(v, 12); }
// Standard deviations: six digits are more than they know.
std::string jsd(double v) { return detail::json_number(v, 6); }

std::string array(const std::vector<double>& v, std::string (*f)(double)) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + f(v[i]);
  return s + "]";
}


}  // namespace

std::string describe_fit(const model::PlantFit& f) {
  std::string s = fmt::format("num = [{:.8g}]", fmt::join(f.tf.num().descending(), ", "));
  s += fmt::format(", den = [{:.8g}]", fmt::join(f.tf.den().descending(), ", "));
  if (f.domain == "time") s += fmt::format(", bias = {:.6g} counts, y0 = {:.6g} rad", f.bias_counts, f.y0_rad);
  return s;
}

std::string fitted_plants_json(const std::vector<model::FittedPlant>& plants) {
  std::string out = "{\n  \"plants\": [";
  for (std::size_t i = 0; i < plants.size(); ++i) {
    const auto& p = plants[i];
    const auto& f = p.fit;
    out += fmt::format("{}\n    {{\n      \"name\": {},\n      \"num\": {},\n      \"den\": {},\n      \"poles\": [",
                       i ? "," : "", detail::json_string(p.name), array(f.tf.num().descending(), jnum), array(f.tf.den().descending(), jnum));
    const auto poles = model::sorted_poles(f);
    for (std::size_t k = 0; k < poles.size(); ++k)
      out += fmt::format("{}[{}, {}]", k ? ", " : "", jnum(poles[k].real()), jnum(poles[k].imag()));
    out += fmt::format("],\n      \"velocity_gain\": {},\n      \"wn_rad_s\": {},\n      \"zeta\": {},\n", jnum(f.velocity_gain),
                       jnum(f.wn_rad_s), jnum(f.zeta));
    out += fmt::format("      \"fit\": {{\"source\": {}, \"method\": {}, \"domain\": {}, \"sample_rate_hz\": {}, \"points\": {}, "
                       "\"iterations\": {}, \"converged\": {}, \"mag_error_db\": {}, \"phase_error_deg\": {}, "
                       "\"nrmse_fit_percent\": {}, \"bias_counts\": {}, \"y0_rad\": {}, \"deadzone_counts\": {}, "
                       "\"clipped_fraction\": {}}},\n",
                       detail::json_string(p.source), detail::json_string(p.frf.method), detail::json_string(f.domain), jnum(p.sample_rate_hz), f.points,
                       f.iterations, f.converged ? "true" : "false", jnum(f.mag_error_db), jnum(f.phase_error_deg),
                       jnum(f.nrmse_fit_percent), jnum(f.bias_counts), jnum(f.y0_rad), jnum(f.deadzone_counts),
                       jnum(p.clipped_fraction));
    const auto [sn, sden] = model::coefficient_stddev(p.fit);
    out += fmt::format("      \"stddev\": {{\"num\": {}, \"den\": {}, \"velocity_gain\": {}, \"wn_rad_s\": {}, \"zeta\": {}, "
                       "\"bias_counts\": {}, \"y0_rad\": {}, \"deadzone_counts\": {}}},\n",
                       array(sn, jsd), array(sden, jsd), jsd(f.velocity_gain_stddev), jsd(f.wn_stddev),
                       jsd(f.zeta_stddev), jsd(f.bias_stddev), jsd(f.y0_stddev), jsd(f.deadzone_stddev));
    // The keys of [plant.friction] (loopsmith-files(5)), and where the deviations came from;
    // null without --friction.
    std::string bootstrap = "null";
    if (const auto& b = f.bootstrap)
      bootstrap = fmt::format("{{\"replicates\": {}, \"noise_rad\": {}, \"count_rad\": {}, \"seed\": {}, \"offsets\": "
                              "{{\"coulomb_deflection_rad\": {}, \"stiction_ratio\": {}, \"velocity_gain\": {}, \"wn_rad_s\": {}, "
                              "\"zeta\": {}}}, \"curvature_stddev\": {{\"coulomb_deflection_rad\": {}, \"stiction_ratio\": {}}}}}",
                              b->replicates, jnum(b->noise_rad), jnum(b->count_rad), b->seed, jnum(b->coulomb_deflection_offset),
                              jnum(b->stiction_ratio_offset), jnum(b->velocity_gain_offset), jnum(b->wn_offset),
                              jnum(b->zeta_offset), jsd(b->coulomb_deflection_curvature_stddev),
                              jsd(b->stiction_ratio_curvature_stddev));
    out += f.friction ? fmt::format("      \"friction\": {{\"coulomb_deflection_rad\": {}, \"stiction_ratio\": {}, "
                                    "\"coulomb_deflection_rad_stddev\": {}, \"stiction_ratio_stddev\": {}, \"bootstrap\": {}}},\n",
                                    jnum(f.friction->coulomb_deflection_rad), jnum(f.friction->stiction_ratio),
                                    jsd(f.friction->coulomb_deflection_stddev), jsd(f.friction->stiction_ratio_stddev),
                                    bootstrap)
                      : "      \"friction\": null,\n";
    // The hydraulic joint the plant linearizes (--hydraulic), over its inertia; null otherwise.
    if (const auto& h = f.hydraulic)
      out += fmt::format("      \"hydraulic\": {{\"leakage_share\": {}, \"supply_acceleration\": {}, "
                         "\"coulomb_acceleration\": {}, \"stiction_acceleration\": {}, \"leakage_share_stddev\": {}, "
                         "\"supply_acceleration_stddev\": {}, \"coulomb_acceleration_stddev\": {}, "
                         "\"stiction_acceleration_stddev\": {}}}\n    }}",
                         jnum(h->leakage_share), jnum(h->supply_acceleration), jnum(h->coulomb_acceleration),
                         jnum(h->stiction_acceleration), jsd(h->leakage_share_stddev), jsd(h->supply_acceleration_stddev),
                         jsd(h->coulomb_acceleration_stddev), jsd(h->stiction_acceleration_stddev));
    else
      out += "      \"hydraulic\": null\n    }";
  }
  out += plants.empty() ? "]\n}\n" : "\n  ]\n}\n";
  return out;
}

std::string fitted_plants_table(const std::vector<model::FittedPlant>& plants, const std::vector<model::Plant>* reference) {
  std::size_t wn = 5;
  for (const auto& p : plants) wn = std::max(wn, p.name.size() + (reference ? 9 : 0));
  wn = std::min<std::size_t>(wn, 40);
  std::string out = fmt::format("{:<{}}  {:>12}  {:>40}  {:>9}  {:>7}  {:>7}  {:>8}  {:>6}\n", "plant", wn, "K", "den",
                                "wn_rad/s", "zeta", "mag_dB", "phase_deg", "fit_%");
  auto den_text = [](const lti::TransferFunction& tf) {
    std::string s;
    for (const double c : tf.den().descending()) s += (s.empty() ? "" : " ") + fmt::format("{:.4g}", c);
    return s;
  };
  for (std::size_t i = 0; i < plants.size(); ++i) {
    const auto& f = plants[i].fit;
    out += fmt::format("{:<{}}  {:>12.7g}  {:>40}  {:>9.5g}  {:>7.4f}  {:>7.3f}  {:>8.3f}  {:>6}\n", plants[i].name, wn,
                       f.velocity_gain, den_text(f.tf), f.wn_rad_s, detail::Shown{f.zeta}, detail::Shown{f.mag_error_db},
                       detail::Shown{f.phase_error_deg},
                       std::isfinite(f.nrmse_fit_percent) ? fmt::format("{:.2f}", f.nrmse_fit_percent) : "-");
    if (reference && i < reference->size()) {
      const auto& r = (*reference)[i];
      // Reference K, wn, zeta of K / (s^I D(s)) with D(0) normalized to 1, by the same rules.
      const auto& den = r.tf.den();
      int I = 0;
      while (I < den.degree() && den[I] == 0.0) ++I;
      const double d0 = den[I];
      const double K = r.tf.num()[0] / d0;
      double w = NAN, z = NAN;  // the lowest complex pair, as the fit's (fill_derived)
      for (const auto p : r.tf.poles())
        if (p.imag() > 0.0 && !(std::abs(p) >= w)) w = std::abs(p), z = -p.real() / std::abs(p);
      std::string rden;
      for (const double c : den.descending()) rden += (rden.empty() ? "" : " ") + fmt::format("{:.4g}", c / d0);
      out += fmt::format("{:<{}}  {:>12.7g}  {:>40}  {:>9.5g}  {:>7.4f}\n", "  " + r.name, wn, K, rden, w, z);
      out += fmt::format("{:<{}}  {:>11.3f}%  {:>40}  {:>8.3f}%  {:>6.2f}%\n", "  diff", wn,
                         detail::Shown{100.0 * (f.velocity_gain / K - 1.0)}, "", detail::Shown{100.0 * (f.wn_rad_s / w - 1.0)},
                         detail::Shown{100.0 * (f.zeta / z - 1.0)});
    }
    if (const auto& h = f.hydraulic) {
      // The joint over its inertia; the torques also as shares of its capacity (D P_s).
      out += fmt::format("{:<{}}  leakage {:.3g} +- {:.2g} of the damping; supply {} rad/s^2\n", "  hydraulic", wn,
                         h->leakage_share, h->leakage_share_stddev,
                         std::isfinite(h->supply_acceleration)
                             ? fmt::format("{:.4g} +- {:.2g}", h->supply_acceleration, h->supply_acceleration_stddev)
                             : std::string("inf (no pressure drop seen)"));
      const auto share = [&](double a) {
        return std::isfinite(h->supply_acceleration) ? fmt::format(" ({:.3g} % of the capacity)", 100.0 * a / h->supply_acceleration)
                                                     : std::string();
      };
      out += h->coulomb_acceleration > 0.0
                 ? fmt::format("{:<{}}  Coulomb {:.4g} +- {:.2g} rad/s^2{}, stiction {:.4g} +- {:.2g} rad/s^2{}\n", "", wn,
                               h->coulomb_acceleration, h->coulomb_acceleration_stddev, share(h->coulomb_acceleration),
                               h->stiction_acceleration, h->stiction_acceleration_stddev, share(h->stiction_acceleration))
                 : fmt::format("{:<{}}  no friction shown\n", "", wn);
    }
    if (f.friction) {
      const auto& fr = *f.friction;
      out += fmt::format("{:<{}}  d = {:.4g} +- {:.2g} mrad, r = {:.4g} +- {:.2g}\n", "  friction", wn, 1e3 * fr.coulomb_deflection_rad,
                         1e3 * fr.coulomb_deflection_stddev, fr.stiction_ratio, fr.stiction_ratio_stddev);
      if (reference && i < reference->size() && (*reference)[i].friction) {
        const auto& rf = *(*reference)[i].friction;
        out += fmt::format("{:<{}}  d = {:.4g} mrad, r = {:.4g}: diff {:.2f}%, {:.2f}%\n", "  " + (*reference)[i].name, wn,
                           1e3 * rf.coulomb_deflection_rad, rf.stiction_ratio,
                           100.0 * (fr.coulomb_deflection_rad / rf.coulomb_deflection_rad - 1.0),
                           100.0 * (fr.stiction_ratio / rf.stiction_ratio - 1.0));
      }
    }
  }
  return out;
}

namespace {

struct BodeCurve {
  std::string name;
  std::vector<double> w, mag_db, phase_deg;  ///< phase empty: a magnitude-only line
  bool markers = false;
  std::string dash;  ///< a line's SVG dash pattern; solid when empty
};

// Unwrapped phase in deg.
std::vector<double> unwrap_deg(const std::vector<std::complex<double>>& h) {
  std::vector<double> ph(h.size());
  for (std::size_t i = 0; i < h.size(); ++i) {
    ph[i] = std::arg(h[i]) * kDegPerRad;
    if (i > 0) ph[i] += 360.0 * std::round((ph[i - 1] - ph[i]) / 360.0);
  }
  return ph;
}

BodeCurve curve_of(const std::string& name, const std::vector<double>& w, const std::vector<std::complex<double>>& h,
                   bool markers) {
  BodeCurve c{name, w, {}, unwrap_deg(h), markers, ""};
  for (const auto& v : h) c.mag_db.push_back(20.0 * std::log10(std::abs(v)));
  return c;
}

std::string bode_svg(const std::vector<std::pair<BodeCurve, std::size_t>>& curves, const std::string& title) {
  double wlo = INFINITY, whi = 0, mlo = INFINITY, mhi = -INFINITY, plo = INFINITY, phi = -INFINITY;
  for (const auto& [c, colour] : curves)
    for (std::size_t i = 0; i < c.w.size(); ++i) {
      if (!std::isfinite(c.mag_db[i])) continue;
      wlo = std::min(wlo, c.w[i]), whi = std::max(whi, c.w[i]);
      mlo = std::min(mlo, c.mag_db[i]), mhi = std::max(mhi, c.mag_db[i]);
      if (i < c.phase_deg.size()) plo = std::min(plo, c.phase_deg[i]), phi = std::max(phi, c.phase_deg[i]);
    }
  if (!(whi > wlo)) wlo = 0.1, whi = 1000, mlo = -100, mhi = 0, plo = -270, phi = 0;
  wlo = std::pow(10.0, std::floor(std::log10(wlo)));
  whi = std::pow(10.0, std::ceil(std::log10(whi)));
  mlo = std::floor(mlo / 20.0) * 20.0, mhi = std::ceil(mhi / 20.0) * 20.0 + (mhi == std::ceil(mhi / 20.0) * 20.0 ? 20 : 0);
  plo = std::floor(plo / 45.0) * 45.0, phi = std::ceil(phi / 45.0) * 45.0;
  if (phi - plo < 90) plo -= 45, phi += 45;
  SvgPlot mag({wlo, whi, true, "frequency (rad/s)", {}}, {mlo, mhi, false, "magnitude (dB)", {}}, title, 960, 420);
  SvgPlot ph({wlo, whi, true, "frequency (rad/s)", {}}, {plo, phi, false, "phase (deg)", {}}, "", 960, 420);
  for (const auto& [c, colour] : curves) {
    LineStyle st{palette(colour), c.markers ? 0.0 : 1.6, c.dash, 1.0};
    if (c.markers) {
      for (std::size_t i = 0; i < c.w.size(); ++i) {
        mag.marker(c.w[i], c.mag_db[i], palette(colour));
        ph.marker(c.w[i], c.phase_deg[i], palette(colour));
      }
      mag.series({}, {}, st, c.name);
    } else {
      mag.series(c.w, c.mag_db, st, c.name);
      if (!c.phase_deg.empty()) ph.polyline(c.w, c.phase_deg, st);
    }
  }
  return "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"960\" height=\"840\" viewBox=\"0 0 960 840\">\n" +
         mag.str() + "<g transform=\"translate(0,420)\">\n" + ph.str() + "</g>\n</svg>\n";
}

}  // namespace

std::string fit_bode_svg(const std::vector<model::FittedPlant>& plants) {
  std::vector<std::pair<BodeCurve, std::size_t>> curves;
  for (std::size_t i = 0; i < plants.size() && i < 10; ++i) {
    const auto& p = plants[i];
    if (p.frf.w_rad_s.empty()) continue;
    curves.emplace_back(curve_of(p.name + " data", p.frf.w_rad_s, p.frf.h, true), i);
    const double lo = p.frf.w_rad_s.front(), hi = p.frf.w_rad_s.back();
    std::vector<double> w;
    for (int k = 0; k < 400; ++k) w.push_back(lo * std::pow(hi / lo, k / 399.0));
    curves.emplace_back(curve_of(p.name + " model", w, ident::model_response(p.fit.tf, w, p.sample_rate_hz), false), i);
    // A stepped sine's harmonics, on the magnitude's scale (|H| times their level), beside what
    // noise alone would give them: where the first stands above the second, the joint is not linear.
    const auto& f = p.frf;
    if (f.distortion_db.size() == f.w_rad_s.size() && f.distortion_floor_db.size() == f.w_rad_s.size()) {
      BodeCurve harm{p.name + " harmonics", {}, {}, {}, false, "6 3"}, floor{p.name + " noise floor", {}, {}, {}, false, "1 3"};
      for (std::size_t k = 0; k < f.w_rad_s.size(); ++k) {
        if (!std::isfinite(f.distortion_db[k]) || !std::isfinite(f.distortion_floor_db[k])) continue;
        const double mag = 20.0 * std::log10(std::abs(f.h[k]));
        harm.w.push_back(f.w_rad_s[k]), harm.mag_db.push_back(mag + f.distortion_db[k]);
        floor.w.push_back(f.w_rad_s[k]), floor.mag_db.push_back(mag + f.distortion_floor_db[k]);
      }
      if (!harm.w.empty()) curves.emplace_back(harm, i), curves.emplace_back(floor, i);
    }
  }
  return bode_svg(curves, "fit-plant: data (markers), fitted models (lines), harmonics (dashed) and their noise floor (dotted)");
}

std::string frf_bode_svg(const std::vector<model::FrequencyResponse>& frfs, const std::string& title) {
  std::vector<std::pair<BodeCurve, std::size_t>> curves;
  for (std::size_t i = 0; i < frfs.size() && i < 10; ++i)
    curves.emplace_back(curve_of(frfs[i].source, frfs[i].w_rad_s, frfs[i].h, true), i);
  return bode_svg(curves, title);
}

std::string level_diagnosis_table(const ident::LevelDiagnosis& d) {
  std::string out = fmt::format("levels {:.4g} and {:.4g} counts: the response's change from the lowest to the highest, "
                                "significant beyond {:g} times its scatter\n",
                                d.low_level, d.high_level, ident::kLevelChangeSigmas);
  out += fmt::format("{:>10}  {:>9}  {:>8}  {:>10}  {:>8}  {}\n", "w_rad/s", "gain_dB", "(sd)", "phase_deg", "(sd)", "verdict");
  for (const auto& c : d.points)
    out += fmt::format("{:>10.4g}  {:>9.3f}  {:>8.3f}  {:>10.3f}  {:>8.3f}  {}\n", c.w_rad_s, c.gain_change_db, c.gain_scatter_db,
                       c.phase_change_deg, c.phase_scatter_deg, ident::to_string(c.verdict));
  const std::string summary = level_diagnosis_summary(d);
  out += summary.empty() ? "verdict: linear within the scatter at every frequency\n" : "verdict: " + summary + "\n";
  return out;
}

std::string motionless_summary(const model::FrequencyResponse& f) {
  const auto d = ident::motionless_points(f);
  if (d.empty()) return {};
  std::vector<std::string> ws;
  for (std::size_t k : d) ws.push_back(fmt::format("{:.4g}", f.w_rad_s[k]));
  return fmt::format("the response carries nothing at {} of {} frequencies ({} rad/s): the joint does not move beyond "
                     "the resolver there (stuck, or moving less than a count); left out of the fit",
                     d.size(), f.w_rad_s.size(), fmt::join(ws, ", "));
}

std::string unsupported_mode_summary(const model::FittedPlant& p) {
  // Moved: the joint's amplitude there (|H| times the step's command) a resolver count at least,
  // where the log says both; else any response at all.
  const auto& f = p.frf;
  const auto dead = ident::motionless_points(f);
  const bool counts = f.output_quantum > 0.0 && f.command_amplitude.size() == f.w_rad_s.size();
  double top = 0.0;
  for (std::size_t i = 0; i < f.w_rad_s.size(); ++i) {
    const bool moved = counts ? std::abs(f.h[i]) * f.command_amplitude[i] >= f.output_quantum
                              : std::find(dead.begin(), dead.end(), i) == dead.end();
    if (moved) top = std::max(top, f.w_rad_s[i]);
  }
  // 10 % above the last frequency with motion: the resonance's own peak is then not in the data.
  if (!(top > 0.0) || !std::isfinite(p.fit.wn_rad_s) || p.fit.wn_rad_s <= 1.1 * top) return {};
  return fmt::format("the fitted resonance (wn {:.4g} rad/s) lies above every frequency the joint moved at (up to {:.4g} "
                     "rad/s): the data do not determine it, whatever its standard deviation says; sweep harder at high "
                     "frequency",
                     p.fit.wn_rad_s, top);
}

std::string bootstrap_summary(const model::PlantFit& f) {
  const auto& b = f.bootstrap;
  if (!b || !f.friction) return "";
  return fmt::format("standard deviations from {} refits of logs simulated from the fit (noise {:.3g} mrad, counts of {:.4g} "
                     "mrad): d {:.3g} rad (the curvature's {:.3g}), r {:.3g} ({:.3g}); the refits' mean is off the fit by d "
                     "{:+.2f} %, r {:+.2f} %, K {:+.3f} %, wn {:+.3f} %, zeta {:+.3f} % (its bias on logs of the fitted joint; "
                     "at the true friction it may be larger)",
                     b->replicates, b->noise_rad * 1e3, b->count_rad * 1e3, f.friction->coulomb_deflection_stddev,
                     b->coulomb_deflection_curvature_stddev, f.friction->stiction_ratio_stddev,
                     b->stiction_ratio_curvature_stddev, 100.0 * b->coulomb_deflection_offset,
                     100.0 * b->stiction_ratio_offset, 100.0 * b->velocity_gain_offset, 100.0 * b->wn_offset,
                     100.0 * b->zeta_offset);
}

std::string distortion_summary(const model::FrequencyResponse& f) {
  const auto d = ident::distorted_points(f);
  if (d.empty()) return {};
  // A frequency once, though a log at several levels has a point there for each (each level's
  // own estimate of it, equal to the digits shown).
  const auto shown = [](double w) { return std::stod(fmt::format("{:.4g}", w)); };
  std::set<double> all, at;
  for (const double w : f.w_rad_s) all.insert(shown(w));
  double worst = -INFINITY;
  for (std::size_t k : d) {
    at.insert(shown(f.w_rad_s[k]));
    worst = std::max(worst, f.distortion_db[k]);
  }
  std::vector<std::string> ws;
  for (const double w : at) ws.push_back(fmt::format("{:.4g}", w));
  return fmt::format("the response is not linear at {} of {} frequencies ({} rad/s{}): their harmonics stand above the "
                     "noise (up to {:.1f} dB of the fundamental)",
                     at.size(), all.size(), fmt::join(ws, ", "), all.size() < f.w_rad_s.size() ? ", at one level or more" : "",
                     worst);
}

std::string level_diagnosis_summary(const ident::LevelDiagnosis& d) {
  std::string out;
  for (const auto v : {ident::LevelVerdict::kHysteresis, ident::LevelVerdict::kAreaLess}) {
    std::vector<double> w;
    for (const auto& c : d.points)
      if (c.verdict == v) w.push_back(c.w_rad_s);
    if (w.empty()) continue;
    out += fmt::format("{}{} at {} of {} frequencies ({:.4g} to {:.4g} rad/s)", out.empty() ? "" : "; ", ident::to_string(v), w.size(),
                       d.points.size(), w.front(), w.back());
  }
  return out;
}

}  // namespace loopsmith::report
