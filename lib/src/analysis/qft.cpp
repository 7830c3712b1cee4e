#include "loopsmith/analysis/qft.hpp"

#include "loopsmith/units.hpp"

#include <fmt/format.h>

#include "loopsmith/analysis/nichols.hpp"
#include "loopsmith/error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace loopsmith::analysis {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

using Intervals = std::vector<std::pair<double, double>>;  // in m (linear), sorted, disjoint

// {m >= 0 : a m^2 + b m + c <= 0}
Intervals quadratic_le_zero(double a, double b, double c) {
  Intervals r;
  auto clip = [&](double lo, double hi) {
    lo = std::max(lo, 0.0);
    if (hi > lo) r.emplace_back(lo, hi);
  };
  if (std::abs(a) < 1e-300) {
    if (b == 0.0) {
      if (c <= 0.0) clip(0.0, kInf);
    } else if (b > 0.0) {
      clip(0.0, -c / b);
    } else {
      clip(-c / b, kInf);
    }
    return r;
  }
  const double disc = b * b - 4.0 * a * c;
  if (disc < 0.0) {
    if (a < 0.0) clip(0.0, kInf);
    return r;
  }
  const double sq = std::sqrt(disc);
  // Numerically stable roots.
  const double q = -0.5 * (b + std::copysign(sq, b));
  double r1 = q / a;
  double r2 = q != 0.0 ? c / q : r1;
  if (r1 > r2) std::swap(r1, r2);
  if (a > 0.0) {
    clip(r1, r2);
  } else {
    clip(0.0, r1);
    clip(r2, kInf);
  }
  return r;
}

Intervals intersect(const Intervals& x, const Intervals& y) {
  Intervals r;
  for (const auto& [a, b] : x)
    for (const auto& [c, d] : y) {
      const double lo = std::max(a, c);
      const double hi = std::min(b, d);
      if (hi > lo) r.emplace_back(lo, hi);
    }
  std::sort(r.begin(), r.end());
  return r;
}

double db(double x) { return 20.0 * std::log10(x); }

}  // namespace

const char* to_string(QftSpec s) {
  switch (s) {
    case QftSpec::kRobustStability: return "robust_stability";
    case QftSpec::kSensitivity: return "sensitivity";
    case QftSpec::kControlEffort: return "control_effort";
  }
  return "?";
}

bool QftResult::all_pass() const {
  for (const auto& c : checks)
    if (!c.pass) return false;
  return true;
}

namespace {

struct Spec {
  QftSpec spec;
  double bound;     // linear
  double bound_db;  // as given
};

// The nominal loop's point and every plant's template point at w, phases in (-360, 0] (where the
// Nichols chart of a type-1 loop lives), each plant's continued from the nominal's so that a
// template is one connected shape.
std::vector<QftTemplatePoint> template_at(const std::vector<model::Plant>& plants, const model::Plant& nominal,
                                          const lti::TransferFunction& comp, double loop_delay_s, double w,
                                          std::pair<double, double>* l0_point) {
  const std::complex<double> p0 = nominal.at(w);
  const std::complex<double> gc = comp.at(w) * std::polar(1.0, -w * loop_delay_s);
  const std::complex<double> l0 = gc * p0;
  double ph0 = std::arg(l0) / kRadPerDeg;
  if (ph0 > 0.0) ph0 -= 360.0;
  *l0_point = {ph0, db(std::abs(l0))};
  std::vector<QftTemplatePoint> tmpl;
  for (const auto& p : plants)
    tmpl.push_back({p.name, ph0 + std::arg(p.at(w) / p0) / kRadPerDeg, db(std::abs(gc * p.at(w)))});
  return tmpl;
}

// The check, directly on every plant: the one closest to failing.
QftCheck check_at(const std::vector<model::Plant>& plants, const lti::TransferFunction& comp, double loop_delay_s, double w,
                  const Spec& sp) {
  const std::complex<double> gc = comp.at(w) * std::polar(1.0, -w * loop_delay_s);
  QftCheck chk{w, sp.spec, "", 0.0, sp.bound_db, true};
  double worst = -kInf;
  for (const auto& p : plants) {
    const std::complex<double> li = gc * p.at(w);
    double v = 0.0;
    switch (sp.spec) {
      case QftSpec::kRobustStability: v = std::abs(li / (1.0 + li)); break;
      case QftSpec::kSensitivity: v = std::abs(1.0 / (1.0 + li)); break;
      case QftSpec::kControlEffort: v = std::abs(gc / (1.0 + li)); break;
    }
    if (db(v) - sp.bound_db > worst) {
      worst = db(v) - sp.bound_db;
      chk.plant = p.name;
      chk.value_db = db(v);
    }
  }
  chk.pass = worst <= 0.0;
  return chk;
}

// The bound: for each nominal phase, the nominal gains that violate the spec on some plant.
QftBound bound_at(const std::vector<model::Plant>& plants, const model::Plant& nominal, double w, const Spec& sp,
                  int phase_points) {
  const std::complex<double> p0 = nominal.at(w);
  const double bound = sp.bound;
  QftBound b{w, sp.spec, {}, {}};
  for (int k = 0; k < phase_points; ++k) {
    const double phi = -360.0 + 360.0 * k / (phase_points - 1);
    Intervals allowed_g{{0.0, kInf}};  // in nominal |L0| (linear)
    for (const auto& p : plants) {
      const std::complex<double> ratio = p.at(w) / p0;  // L_i = L0 * ratio
      const double rho = std::abs(ratio);
      const double c = std::cos(phi * kRadPerDeg + std::arg(ratio));
      Intervals m_ok;
      switch (sp.spec) {
        case QftSpec::kRobustStability:
          m_ok = quadratic_le_zero(1.0 - bound * bound, -2.0 * bound * bound * c, -bound * bound);
          break;
        case QftSpec::kSensitivity:
          m_ok = quadratic_le_zero(-bound * bound, -2.0 * bound * bound * c, 1.0 - bound * bound);
          break;
        case QftSpec::kControlEffort: {
          const double pi_mag = std::abs(p.at(w));
          const double U = bound;  // counts per rad of reference
          m_ok = quadratic_le_zero(1.0 / (pi_mag * pi_mag) - U * U, -2.0 * U * U * c, -U * U);
          break;
        }
      }
      for (auto& [lo, hi] : m_ok) {
        lo /= rho;
        hi /= rho;
      }
      allowed_g = intersect(allowed_g, m_ok);
    }
    // Complement in dB.
    std::vector<std::pair<double, double>> forb;
    double from = -kInf;
    for (const auto& [lo, hi] : allowed_g) {
      const double lo_db = lo > 0.0 ? db(lo) : -kInf;
      if (lo_db > from) forb.emplace_back(from, lo_db);
      from = std::isinf(hi) ? kInf : db(hi);
    }
    if (from < kInf) forb.emplace_back(from, kInf);
    b.phase_deg.push_back(phi);
    b.forbidden_db.push_back(std::move(forb));
  }
  return b;
}

}  // namespace

void QftOptions::validate(std::size_t plants) const {
  for (double w : w_design_rad_s)
    if (!(w > 0.0 && std::isfinite(w)))
      throw UsageError(fmt::format("`QftOptions::w_design_rad_s` {}: frequencies must be positive", w));
  if (w_design_rad_s.empty()) throw UsageError("`QftOptions::w_design_rad_s` is empty");
  model::require_delay(loop_delay_s, "QftOptions::loop_delay_s");
  if (nominal >= plants) throw UsageError("`QftOptions::nominal`: no plant of that name");
  if ((mu_db && !std::isfinite(*mu_db)) || (delta_db && !std::isfinite(*delta_db)))
    throw UsageError("`QftOptions::mu_db` and `QftOptions::delta_db` must be finite numbers of dB");
  if (!(theta_max_rad > 0.0 && std::isfinite(theta_max_rad) && limit_counts > 0.0 && std::isfinite(limit_counts)))
    throw UsageError("`QftOptions::theta_max_rad` and `QftOptions::limit_counts` must be positive");
  if (phase_points < 2) throw UsageError("`QftOptions::phase_points` must be at least 2");
}

QftResult analyze_qft(const std::vector<model::Plant>& plants, const lti::TransferFunction& comp, const QftOptions& opt,
                      const QftCloud* cloud) {
  opt.validate(plants.size());
  if (cloud && cloud->hull.size() != opt.w_design_rad_s.size())
    throw UsageError("`QftCloud::hull` must have one list a design frequency");
  QftResult r;
  r.options = opt;
  const model::Plant& nominal = plants.at(opt.nominal);
  r.nominal = nominal.name;
  std::vector<Spec> specs;
  if (opt.mu_db) specs.push_back({QftSpec::kRobustStability, std::pow(10.0, *opt.mu_db / 20.0), *opt.mu_db});
  if (opt.delta_db) specs.push_back({QftSpec::kSensitivity, std::pow(10.0, *opt.delta_db / 20.0), *opt.delta_db});
  if (opt.control_effort)
    specs.push_back({QftSpec::kControlEffort, opt.limit_counts / opt.theta_max_rad, db(opt.limit_counts / opt.theta_max_rad)});
  // With a cloud: the check on the set and the whole region, templates and bounds on the set and
  // the region's hull at each frequency.
  std::vector<model::Plant> checked = plants;
  if (cloud) {
    checked.insert(checked.end(), cloud->region.begin(), cloud->region.end());
    r.cloud_confidence = cloud->confidence;
    r.cloud_region = cloud->region.size();
  }
  for (std::size_t k = 0; k < opt.w_design_rad_s.size(); ++k) {
    const double w = opt.w_design_rad_s[k];
    std::vector<model::Plant> shaped = plants;
    if (cloud) {
      for (std::size_t i : cloud->hull[k]) shaped.push_back(cloud->region.at(i));
      r.cloud_hull.push_back(cloud->hull[k].size());
    }
    std::pair<double, double> l0;
    r.templates.push_back(template_at(shaped, nominal, comp, opt.loop_delay_s, w, &l0));
    r.nominal_points.push_back(l0);
    for (const auto& sp : specs) {
      r.checks.push_back(check_at(checked, comp, opt.loop_delay_s, w, sp));
      r.bounds.push_back(bound_at(shaped, nominal, w, sp, opt.phase_points));
    }
  }
  if (opt.nominal_curve) {
    const LoopShape shape(lti::series(lti::zpk(comp), model::loop_plant(nominal, 0.0, opt.loop_delay_s)));
    for (double w : lti::log_grid(1e-3, 1e3, 600)) {
      const auto pt = shape.at(w);
      r.nominal_curve.emplace_back(pt.phase_deg, pt.gain_db);
    }
  }
  return r;
}

std::vector<std::string> check_qft(const QftResult& q) {
  std::vector<std::string> fails;
  for (const auto& c : q.checks)
    if (!c.pass)
      fails.push_back(fmt::format("{} at {:g} rad/s on {}: {:.2f} dB > {:.2f} dB", to_string(c.spec), c.w_rad_s, c.plant,
                                  c.value_db, c.bound_db));
  return fails;
}

}  // namespace loopsmith::analysis
