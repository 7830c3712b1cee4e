#include "loopsmith/analysis/limit_cycle.hpp"

#include "loopsmith/units.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <utility>

#include "loopsmith/lti/state_space.hpp"

namespace loopsmith::analysis {

namespace {
using C = std::complex<double>;
}  // namespace

C LoopFunction::at(double w) const { return axis.value(zpk.y_of(w)); }

C LoopFunction::d_dw(double w) const {
  const double y = zpk.y_of(w);
  const double T = zpk.sample_time_s;
  const double dy = T > 0.0 ? 1.0 / std::pow(std::cos(0.5 * w * T), 2) : 1.0;  // dy/dw
  return axis.value(y) * C(axis.dlog_mag(y), axis.dphase(y)) * dy;
}

LoopFunction make_loop(const lti::TransferFunction& comp, const lti::TransferFunction& plant, double T, double delay) {
  model::Plant p;
  p.tf = plant;
  const lti::Zpk c = T > 0.0 ? lti::tustin(lti::zpk(comp), T) : lti::zpk(comp);
  return LoopFunction(lti::series(c, model::loop_plant(p, T, delay)));
}

namespace {

struct Point {
  double phase;  // deg, unwrapped along its curve
  double gain;   // dB
  double param;  // w or A
};

std::vector<Point> unwrap(std::vector<Point> p) {
  for (std::size_t i = 1; i < p.size(); ++i) {
    double d = p[i].phase - p[i - 1].phase;
    d -= 360.0 * std::round(d / 360.0);
    p[i].phase = p[i - 1].phase + d;
  }
  return p;
}

// Intersection of segments (a0, a1) and (b0, b1) in the plane: the fractions along each.
bool intersect(const Point& a0, const Point& a1, const Point& b0, const Point& b1, double shift, double* ta, double* tb) {
  const double ax = a1.phase - a0.phase, ay = a1.gain - a0.gain;
  const double bx = b1.phase - b0.phase, by = b1.gain - b0.gain;
  const double den = ax * by - ay * bx;
  if (den == 0.0) return false;
  const double cx = (b0.phase + shift) - a0.phase, cy = b0.gain - a0.gain;
  const double s = (cx * by - cy * bx) / den;
  const double t = (cx * ay - cy * ax) / den;
  if (s < 0.0 || s > 1.0 || t < 0.0 || t > 1.0) return false;
  *ta = s;
  *tb = t;
  return true;
}

C df(const model::Nonlinearity& e, double A) { return model::describing_function(e, A); }

}  // namespace

namespace {

// The loop's curve L(jw) on the Nichols plane, w log spaced up to just below Nyquist.
std::vector<Point> loop_curve(const LoopFunction& L, const LimitCycleOptions& opt) {
  const double w_hi = std::min(opt.w_max_rad_s, 0.9999 * L.w_end());
  std::vector<Point> lc;
  lc.reserve(static_cast<std::size_t>(opt.w_points));
  for (int i = 0; i < opt.w_points; ++i) {
    const double w = opt.w_min_rad_s * std::pow(w_hi / opt.w_min_rad_s, static_cast<double>(i) / (opt.w_points - 1));
    const C l = L.at(w);
    lc.push_back({std::arg(l) * kDegPerRad, 20.0 * std::log10(std::abs(l)), w});
  }
  return unwrap(std::move(lc));
}

// -1/N(A) for A log spaced over [a0, a0 span].
std::vector<Point> locus(const model::Nonlinearity& e, double a0, double span, int points) {
  std::vector<Point> cc;
  for (int i = 0; i < points; ++i) {
    const double A = a0 * std::pow(span, static_cast<double>(i) / (points - 1));
    const C n = df(e, A);
    if (std::abs(n) == 0.0) continue;
    const C c = -1.0 / n;
    cc.push_back({std::arg(c) * kDegPerRad, 20.0 * std::log10(std::abs(c)), A});
  }
  return unwrap(std::move(cc));
}

// The whole turns by which the critical locus is shifted to meet every branch of the loop's phase.
std::pair<int, int> turns(const std::vector<Point>& lc, const std::vector<Point>& cc) {
  double lmin = 1e300, lmax = -1e300, cmin = 1e300, cmax = -1e300;
  for (const auto& p : lc) lmin = std::min(lmin, p.phase), lmax = std::max(lmax, p.phase);
  for (const auto& p : cc) cmin = std::min(cmin, p.phase), cmax = std::max(cmax, p.phase);
  return {static_cast<int>(std::floor((lmin - cmax) / 360.0)), static_cast<int>(std::ceil((lmax - cmin) / 360.0))};
}

// Where the two polylines cross: (A, w) seeds for Newton.
std::vector<std::pair<double, double>> crossings(const std::vector<Point>& lc, const std::vector<Point>& cc,
                                                 std::pair<int, int> k) {
  std::vector<std::pair<double, double>> seeds;
  for (int t = k.first; t <= k.second; ++t) {
    const double shift = 360.0 * t;
    for (std::size_t j = 0; j + 1 < cc.size(); ++j) {
      const double plo = std::min(cc[j].phase, cc[j + 1].phase) + shift, phi = std::max(cc[j].phase, cc[j + 1].phase) + shift;
      const double glo = std::min(cc[j].gain, cc[j + 1].gain), ghi = std::max(cc[j].gain, cc[j + 1].gain);
      for (std::size_t i = 0; i + 1 < lc.size(); ++i) {
        if (std::max(lc[i].phase, lc[i + 1].phase) < plo || std::min(lc[i].phase, lc[i + 1].phase) > phi) continue;
        if (std::max(lc[i].gain, lc[i + 1].gain) < glo || std::min(lc[i].gain, lc[i + 1].gain) > ghi) continue;
        double ta = 0, tb = 0;
        if (intersect(lc[i], lc[i + 1], cc[j], cc[j + 1], shift, &ta, &tb)) {
          const double w = lc[i].param * std::pow(lc[i + 1].param / lc[i].param, ta);
          const double A = cc[j].param * std::pow(cc[j + 1].param / cc[j].param, tb);
          seeds.emplace_back(A, w);
        }
      }
    }
  }
  return seeds;
}

// dN/dA by central differences (one-sided at the threshold a0).
C df_slope(const model::Nonlinearity& e, double A, double a0) {
  const double h = 1e-6 * A;
  const double Ah = std::max(A - h, a0);
  return (df(e, A + h) - df(e, Ah)) / (A + h - Ah);
}

// Newton in (ln A, ln w) on R = 1 + N(A) L(jw) from a seed; the cycle and its Loeb stability, or
// nothing when it does not converge to a residual under 1e-12.
std::optional<LimitCycle> refine(const model::Nonlinearity& e, const LoopFunction& L, double A, double w, double a0) {
  bool ok = false;
  for (int it = 0; it < 60; ++it) {
    const C n = df(e, A);
    const C l = L.at(w);
    const C r = 1.0 + n * l;
    const C ra = A * df_slope(e, A, a0) * l;  // dR / d ln A
    const C rw = w * n * L.d_dw(w);          // dR / d ln w
    const double det = ra.real() * rw.imag() - ra.imag() * rw.real();
    if (det == 0.0 || !std::isfinite(det)) break;
    const double da = (r.real() * rw.imag() - r.imag() * rw.real()) / det;
    const double dw = (ra.real() * r.imag() - ra.imag() * r.real()) / det;
    const double step = std::min(1.0, 0.5 / std::max(std::abs(da), std::abs(dw)));  // damp large steps
    A = std::max(A * std::exp(-step * da), a0);
    w = w * std::exp(-step * dw);
    if (!(w > 0.0 && w < L.w_end())) break;
    if (std::abs(1.0 + df(e, A) * L.at(w)) < 1e-13) {
      ok = true;
      break;
    }
  }
  const double resid = std::abs(1.0 + df(e, A) * L.at(w));
  if (!ok && !(resid < 1e-12)) return std::nullopt;
  LimitCycle c;
  c.amplitude_rad = A;
  c.w_rad_s = w;
  c.residual = resid;
  c.joint_amplitude_rad = e.output_amplitude(A);
  const C ra = df_slope(e, A, a0) * L.at(w), rw = df(e, A) * L.d_dw(w);
  c.loeb = ra.real() * rw.imag() - rw.real() * ra.imag();
  c.stable = c.loeb > 0.0;
  return c;
}

// Without a crossing: the gain gap where the phases match, looked for both ways (along the
// critical locus at each loop phase, and along the loop at each critical phase).
void closest_approach(const std::vector<Point>& lc, const std::vector<Point>& cc, std::pair<int, int> k,
                      LimitCycleResult& res) {
  double best = std::numeric_limits<double>::infinity();
  auto consider = [&](double gap, double w, double A) {
    if (std::abs(gap) < std::abs(best)) {
      best = gap;
      res.closest_w_rad_s = w;
      res.closest_amplitude_rad = A;
    }
  };
  for (int t = k.first; t <= k.second; ++t) {
    const double sh = 360.0 * t;
    for (const auto& p : lc)
      for (std::size_t j = 0; j + 1 < cc.size(); ++j) {
        const double a = cc[j].phase + sh, b = cc[j + 1].phase + sh;
        if ((p.phase - a) * (p.phase - b) > 0.0 || a == b) continue;
        const double u = (p.phase - a) / (b - a);
        consider(p.gain - (cc[j].gain + u * (cc[j + 1].gain - cc[j].gain)), p.param,
                 cc[j].param * std::pow(cc[j + 1].param / cc[j].param, u));
      }
    for (const auto& q : cc)
      for (std::size_t i = 0; i + 1 < lc.size(); ++i) {
        const double a = lc[i].phase, b = lc[i + 1].phase, ph = q.phase + sh;
        if ((ph - a) * (ph - b) > 0.0 || a == b) continue;
        const double u = (ph - a) / (b - a);
        consider(lc[i].gain + u * (lc[i + 1].gain - lc[i].gain) - q.gain,
                 lc[i].param * std::pow(lc[i + 1].param / lc[i].param, u), q.param);
      }
  }
  res.closest_approach_db = best;
}

}  // namespace

LimitCycleResult find_limit_cycles(const model::Nonlinearity& e, const LoopFunction& L, const LimitCycleOptions& opt) {
  LimitCycleResult res;
  const std::vector<Point> lc = loop_curve(L, opt);
  // A from just above the element's threshold over a_span; an element without a threshold
  // (relay, saturation) gets sixteen decades around 1.
  const bool has_threshold = e.threshold() > 0.0;
  const double a0 = has_threshold ? e.threshold() * (1.0 + 1e-7) : 1e-8;
  const std::vector<Point> cc = locus(e, a0, has_threshold ? opt.a_span : 1e16, has_threshold ? opt.a_points : 4 * opt.a_points);
  if (cc.size() < 2) return res;
  const auto k = turns(lc, cc);
  for (auto [A, w] : crossings(lc, cc, k)) {
    const auto c = refine(e, L, A, w, a0);
    if (!c) continue;
    bool dup = false;
    for (const auto& o : res.cycles)
      if (std::abs(o.amplitude_rad - c->amplitude_rad) < 1e-7 * c->amplitude_rad &&
          std::abs(o.w_rad_s - c->w_rad_s) < 1e-7 * c->w_rad_s)
        dup = true;
    if (!dup) res.cycles.push_back(*c);
  }
  std::sort(res.cycles.begin(), res.cycles.end(), [](const auto& a, const auto& b) { return a.amplitude_rad < b.amplitude_rad; });
  if (res.cycles.empty()) closest_approach(lc, cc, k, res);
  return res;
}

NicholsCurve critical_locus(const model::Nonlinearity& e, double a_from, double span, int points,
                            std::vector<double>* amplitudes) {
  NicholsCurve c;
  c.name = e.name();
  const auto cc = locus(e, a_from, span, points);
  const double shift = !cc.empty() && cc.front().phase > 0.0 ? -360.0 : 0.0;
  for (const auto& p : cc) {
    c.phase_deg.push_back(p.phase + shift);
    c.gain_db.push_back(p.gain);
    if (amplitudes) amplitudes->push_back(p.param);
  }
  return c;
}

std::optional<LimitCycle> refine_limit_cycle(const model::Nonlinearity& e, const LoopFunction& L, double A, double w) {
  const double a0 = e.threshold() > 0.0 ? e.threshold() * (1.0 + 1e-7) : 1e-8;
  return refine(e, L, A, w, a0);
}

}  // namespace loopsmith::analysis
