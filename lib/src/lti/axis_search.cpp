#include "loopsmith/lti/axis_search.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <queue>

namespace loopsmith::lti {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kEps = std::numeric_limits<double>::epsilon();

// The part of the axis searched by bisection, and its pieces between roots on the axis.
struct Domain {
  double y_lo = 0.0, y_hi = 0.0;
  std::vector<std::pair<double, double>> pieces;
};

Domain domain_of(const AxisLoop& L) {
  Domain d;
  d.y_lo = 1e-9 * L.min_root_modulus();
  d.y_hi = 1e9 * L.max_root_modulus();
  double from = d.y_lo;
  for (double s : L.axis_singularities()) {
    if (s <= d.y_lo || s >= d.y_hi) continue;
    d.pieces.emplace_back(from, s * (1.0 - 4.0 * kEps));
    from = s * (1.0 + 4.0 * kEps);
  }
  d.pieces.emplace_back(from, d.y_hi);
  return d;
}

double split(double l, double h) { return (l > 0.0 && h > 2.0 * l) ? std::sqrt(l * h) : 0.5 * (l + h); }

// The root of f in (l, h), f(l) and f(h) of opposite signs, f increasing or decreasing there:
// Newton steps kept inside the bracket, bisection (geometric over wide brackets) otherwise.
template <class F, class DF>
double refine(const F& f, const DF& df, double l, double h, double fl, double fh) {
  for (int it = 0; it < 200 && h > 4.0 * l && l > 0.0; ++it) {
    const double m = std::sqrt(l * h);
    const double fm = f(m);
    if (fm == 0.0) return m;
    if ((fm < 0.0) == (fl < 0.0)) l = m, fl = fm;
    else h = m, fh = fm;
  }
  double x = fl == fh ? 0.5 * (l + h) : l - fl * (h - l) / (fh - fl);
  if (!(x > l && x < h)) x = 0.5 * (l + h);
  for (int it = 0; it < 200; ++it) {
    const double fx = f(x);
    if (fx == 0.0) return x;
    if ((fx < 0.0) == (fl < 0.0)) l = x, fl = fx;
    else h = x, fh = fx;
    if (h - l <= 4.0 * kEps * h) break;
    const double d = df(x);
    double nx = d != 0.0 ? x - fx / d : 0.5 * (l + h);
    if (!(nx > l && nx < h)) nx = 0.5 * (l + h);
    if (std::abs(nx - x) <= 2.0 * kEps * std::abs(x)) return nx;
    x = nx;
  }
  return 0.5 * (l + h);
}

// The targets pi (2k + 1) in [lo, hi].
std::pair<long, long> odd_pi_targets(double lo, double hi) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) return {0, -1};
  return {static_cast<long>(std::ceil((lo - kPi) / (2.0 * kPi))), static_cast<long>(std::floor((hi - kPi) / (2.0 * kPi)))};
}

double target_of(long k) { return kPi * (2.0 * static_cast<double>(k) + 1.0); }

struct Interval {
  double l, h;
  int depth;
};

constexpr int kMaxDepth = 400;

// Roots of g = ln|L| in (l, h).
void isolate_gain(const AxisLoop& L, double l, double h, AxisPoints& out) {
  auto f = [&](double y) { return L.log_mag(y); };
  auto df = [&](double y) { return L.dlog_mag(y); };
  std::vector<Interval> stack{{l, h, 0}};
  std::vector<double> found;
  while (!stack.empty()) {
    const Interval iv = stack.back();
    stack.pop_back();
    const auto r = L.log_mag_range(iv.l, iv.h);
    if (r.first > 0.0 || r.second < 0.0) continue;
    const auto dr = L.dlog_mag_range(iv.l, iv.h);
    if (dr.first > 0.0 || dr.second < 0.0) {
      const double fl = f(iv.l), fh = f(iv.h);
      if (fl == 0.0) found.push_back(iv.l);
      else if (fh != 0.0 && (fl < 0.0) != (fh < 0.0)) found.push_back(refine(f, df, iv.l, iv.h, fl, fh));
      continue;
    }
    if (iv.depth >= kMaxDepth || iv.h - iv.l <= 1e-14 * iv.h) {
      const double m = 0.5 * (iv.l + iv.h);
      if (std::abs(f(m)) <= 1e-10) found.push_back(m);  // a tangency: |L| touches 1
      else out.complete = false;
      continue;
    }
    const double m = split(iv.l, iv.h);
    stack.push_back({m, iv.h, iv.depth + 1});
    stack.push_back({iv.l, m, iv.depth + 1});
  }
  out.y.insert(out.y.end(), found.begin(), found.end());
}

// Points in (l, h) where the phase is an odd multiple of pi, where |L| can reach the floor.
void isolate_phase(const AxisLoop& L, double l, double h, double floor, int max_points, AxisPoints& out) {
  auto f = [&](double y) { return L.phase(y); };
  auto df = [&](double y) { return L.dphase(y); };
  std::vector<Interval> stack{{l, h, 0}};
  while (!stack.empty()) {
    if (static_cast<int>(out.y.size()) >= max_points) {
      out.truncated = true;
      return;
    }
    const Interval iv = stack.back();
    stack.pop_back();
    if (floor > -1e299 && L.log_mag_range(iv.l, iv.h).second < floor) continue;
    const auto r = L.phase_range(iv.l, iv.h);
    const auto [k0, k1] = odd_pi_targets(r.first, r.second);
    if (std::isfinite(r.first) && std::isfinite(r.second) && k0 > k1) continue;
    const auto dr = L.dphase_range(iv.l, iv.h);
    if (std::isfinite(r.first) && (dr.first > 0.0 || dr.second < 0.0)) {
      const double fl = f(iv.l), fh = f(iv.h);
      const auto [a, b] = odd_pi_targets(std::min(fl, fh), std::max(fl, fh));
      // With a floor (a loop with a delay, whose phase falls without end), an interval that
      // crosses many targets is split first, so that the parts where |L| is below the floor are
      // dropped before their crossings are solved: over [13, 4e10] rad/s a 0.9 s delay has 6e9
      // of them, and only the first few have |L| above -120 dB.
      const bool splittable = iv.depth < kMaxDepth && iv.h - iv.l > 1e-14 * iv.h;
      if (floor > -1e299 && b - a >= 16 && splittable) {
        const double m = split(iv.l, iv.h);
        stack.push_back({m, iv.h, iv.depth + 1});
        stack.push_back({iv.l, m, iv.depth + 1});
        continue;
      }
      std::vector<double> roots;
      for (long k = a; k <= b; ++k) {
        const double t = target_of(k);
        const auto g = [&](double y) { return f(y) - t; };
        const double gl = fl - t, gh = fh - t;
        double root = 0.0;
        if (gl == 0.0) root = iv.l;
        else if (gh != 0.0 && (gl < 0.0) != (gh < 0.0)) root = refine(g, df, iv.l, iv.h, gl, gh);
        else continue;
        if (floor > -1e299 && L.log_mag(root) < floor) continue;  // below the floor: not wanted
        roots.push_back(root);
      }
      std::sort(roots.begin(), roots.end());
      out.y.insert(out.y.end(), roots.begin(), roots.end());
      continue;
    }
    if (iv.depth >= kMaxDepth || iv.h - iv.l <= 1e-14 * iv.h) {
      const double m = 0.5 * (iv.l + iv.h);
      const double ph = f(m);
      const double dist = std::abs(std::remainder(ph - kPi, 2.0 * kPi));
      if (dist <= 1e-10) out.y.push_back(m);  // the phase touches -180 deg
      else out.complete = false;
      continue;
    }
    const double m = split(iv.l, iv.h);
    stack.push_back({m, iv.h, iv.depth + 1});
    stack.push_back({iv.l, m, iv.depth + 1});
  }
}

// A root of f = ln|L| in a tail where L follows its asymptote c + s ln y: bracketed around
// the asymptote's root y_est, then refined.
void tail_gain_root(const AxisLoop& L, double y_est, double lo_limit, double hi_limit, AxisPoints& out) {
  auto f = [&](double y) { return L.log_mag(y); };
  auto df = [&](double y) { return L.dlog_mag(y); };
  double l = std::max(y_est / 2.0, lo_limit), h = std::min(y_est * 2.0, hi_limit);
  for (int i = 0; i < 200 && (f(l) < 0.0) == (f(h) < 0.0); ++i) {
    l = std::max(l / 2.0, lo_limit);
    h = std::min(h * 2.0, hi_limit);
  }
  const double fl = f(l), fh = f(h);
  if (fl == 0.0) out.y.push_back(l);
  else if ((fl < 0.0) != (fh < 0.0)) out.y.push_back(refine(f, df, l, h, fl, fh));
  else out.complete = false;
}

}  // namespace

AxisPoints unit_gain_points(const AxisLoop& L) {
  AxisPoints out;
  const Domain d = domain_of(L);
  // Below y_lo: ln|L| = ln|K| + nu ln y within 1e-8, monotone when nu != 0.
  if (L.nu() != 0) {
    const double g = L.log_mag(d.y_lo);
    if (g == 0.0) out.y.push_back(d.y_lo);
    else if ((g > 0.0) == (L.nu() > 0))
      tail_gain_root(L, d.y_lo * std::exp(-g / L.nu()), 0.0, d.y_lo, out);
  }
  for (const auto& [l, h] : d.pieces) isolate_gain(L, l, h, out);
  // Above y_hi: ln|L| = ln|k| + mu ln y within 1e-8.
  if (L.relative_degree() < 0) {
    const double g = L.log_mag(d.y_hi);
    if (g > 0.0) tail_gain_root(L, d.y_hi * std::exp(-g / L.relative_degree()), d.y_hi, kInf, out);
  }
  std::sort(out.y.begin(), out.y.end());
  out.y.erase(std::unique(out.y.begin(), out.y.end(), [](double a, double b) { return std::abs(a - b) <= 1e-12 * b; }),
              out.y.end());
  return out;
}

AxisPoints negative_real_points(const AxisLoop& L, double floor, int max_points) {
  AxisPoints out;
  const Domain d = domain_of(L);
  for (const auto& [l, h] : d.pieces) isolate_phase(L, l, h, floor, max_points, out);
  // Above y_hi. Without a delay the phase tends to its limit monotonically (within 1e-8): a
  // target between phase(y_hi) and the limit is crossed once. With one, it falls without end:
  // windows [Y, 2Y] (where the phase is monotone) until |L| is below the floor.
  if (L.delay_s() == 0.0) {
    double y = d.y_hi;
    const double p_hi = L.phase(y);
    const double p_far = L.phase(1e280);
    const auto [a, b] = odd_pi_targets(std::min(p_hi, p_far), std::max(p_hi, p_far));
    for (long k = a; k <= b && static_cast<int>(out.y.size()) < max_points; ++k) {
      const double t = target_of(k);
      if (std::abs(t - p_far) <= 1e-9) continue;  // reached only in the limit (a crossing at infinity)
      double h = y * 2.0;
      for (int i = 0; i < 2000 && (L.phase(h) - t < 0.0) == (p_hi - t < 0.0); ++i) h *= 2.0;
      const auto g = [&](double v) { return L.phase(v) - t; };
      const auto dg = [&](double v) { return L.dphase(v); };
      if ((L.phase(h) - t < 0.0) != (p_hi - t < 0.0)) out.y.push_back(refine(g, dg, y, h, p_hi - t, L.phase(h) - t));
    }
  } else {
    double Y = d.y_hi;
    for (int w = 0; w < 4000; ++w) {
      if (static_cast<int>(out.y.size()) >= max_points) {
        out.truncated = true;
        break;
      }
      if (L.log_mag(Y) < floor && L.relative_degree() < 0) break;
      isolate_phase(L, Y, 2.0 * Y, floor, max_points, out);
      Y *= 2.0;
      if (!std::isfinite(Y)) break;
    }
  }
  std::sort(out.y.begin(), out.y.end());
  out.y.erase(std::unique(out.y.begin(), out.y.end(), [](double a, double b) { return std::abs(a - b) <= 1e-12 * b; }),
              out.y.end());
  return out;
}

namespace {

// min |1 + r e^{j theta}| over r in [rlo, rhi], theta in [tlo, thi]: on the ray theta = pi when
// the sector holds it, else on the nearer of its two boundary rays.
double sector_distance(double rlo, double rhi, double tlo, double thi) {
  if (!(thi - tlo < 2.0 * kPi)) return (rlo <= 1.0 && 1.0 <= rhi) ? 0.0 : std::min(std::abs(1.0 - rlo), std::abs(1.0 - rhi));
  const auto [k0, k1] = odd_pi_targets(tlo, thi);
  if (k0 <= k1) return (rlo <= 1.0 && 1.0 <= rhi) ? 0.0 : std::min(std::abs(1.0 - rlo), std::abs(1.0 - rhi));
  auto ray = [&](double t) {
    const double c = std::cos(t);
    const double r = std::clamp(-c, rlo, rhi);
    if (!std::isfinite(r)) return kInf;
    return std::sqrt(std::max(0.0, 1.0 + 2.0 * r * c + r * r));
  };
  return std::min(ray(tlo), ray(thi));
}

// Interval arithmetic, enough for the mean-value bound below.
struct Iv {
  double lo, hi;
};
Iv operator+(Iv a, Iv b) { return {a.lo + b.lo, a.hi + b.hi}; }
Iv operator-(Iv a, Iv b) { return {a.lo - b.hi, a.hi - b.lo}; }
Iv operator*(Iv a, Iv b) {
  const double p[] = {a.lo * b.lo, a.lo * b.hi, a.hi * b.lo, a.hi * b.hi};
  return {*std::min_element(p, p + 4), *std::max_element(p, p + 4)};
}
Iv sqr(Iv a) {
  const double l = a.lo * a.lo, h = a.hi * a.hi;
  if (a.lo <= 0.0 && a.hi >= 0.0) return {0.0, std::max(l, h)};
  return {std::min(l, h), std::max(l, h)};
}
// cos over [t0, t1].
Iv cos_range(double t0, double t1) {
  if (!(t1 - t0 < 2.0 * kPi)) return {-1.0, 1.0};
  const double c0 = std::cos(t0), c1 = std::cos(t1);
  Iv r{std::min(c0, c1), std::max(c0, c1)};
  if (std::floor(t1 / (2.0 * kPi)) > std::floor(t0 / (2.0 * kPi)) || std::fmod(t0, 2.0 * kPi) == 0.0) r.hi = 1.0;
  const auto [k0, k1] = odd_pi_targets(t0, t1);
  if (k0 <= k1) r.lo = -1.0;
  return r;
}

struct Node {
  double bound, l, h;
  bool operator<(const Node& o) const { return bound > o.bound; }  // smallest bound first
};

}  // namespace

AxisMinimum min_return_difference(const AxisLoop& L, const AxisLoop* W) {
  AxisMinimum best{kInf, 0.0, false, true};
  auto value = [&](double y) {
    const double d = std::abs(1.0 + L.value(y));
    return W ? d * std::exp(-W->log_mag(y)) : d;
  };
  auto consider = [&](double y) {
    const double v = value(y);
    if (v < best.value) best = {v, y, false, true};
  };
  // The larger of two lower bounds over [l, h]: the distance from -1 to L's annular sector
  // (first order in the width: wide intervals), and the mean-value form of F = |1 + L|^2 / |W|^2,
  // F(y) >= F(m) + F'([l, h]) (y - m), with F' = 2 Re(conj(1 + L) L (g' + j phi')) (times the
  // weight, less 2 gW' F): second order, so a smooth minimum costs a fixed number of
  // intervals per level instead of O(1 / sqrt(gap)).
  auto bound = [&](double l, double h) {
    const auto g = L.log_mag_range(l, h);
    const auto p = L.phase_range(l, h);
    const double rlo = std::exp(g.first), rhi = std::exp(g.second);
    double b = sector_distance(rlo, rhi, p.first, p.second);
    Iv e{1.0, 1.0};
    if (W) {
      const auto gw = W->log_mag_range(l, h);
      b *= std::exp(-gw.second);
      e = {std::exp(-2.0 * gw.second), std::exp(-2.0 * gw.first)};
    }
    if (!std::isfinite(rhi) || !std::isfinite(p.first) || !std::isfinite(p.second)) return b;
    const Iv r{rlo, rhi};
    const Iv re = r * cos_range(p.first, p.second);
    const Iv im = r * cos_range(p.first - 0.5 * kPi, p.second - 0.5 * kPi);  // sin t = cos(t - pi/2)
    const auto dg = L.dlog_mag_range(l, h);
    const auto dp = L.dphase_range(l, h);
    const Iv g1{dg.first, dg.second}, p1{dp.first, dp.second};
    const Iv pre = re * g1 - im * p1, pim = re * p1 + im * g1;
    const Iv one_re = re + Iv{1.0, 1.0};
    Iv df = Iv{2.0, 2.0} * (one_re * pre + im * pim);
    if (W) {
      const auto dgw = W->dlog_mag_range(l, h);
      df = e * (df - Iv{2.0 * dgw.first, 2.0 * dgw.second} * (sqr(one_re) + sqr(im)));
    }
    const double m = 0.5 * (l + h);
    const double vm = value(m);
    const Iv step = df * Iv{l - m, h - m};
    const double f_lo = vm * vm + step.lo;
    if (std::isfinite(f_lo) && f_lo > 0.0) b = std::max(b, std::sqrt(f_lo));
    return b;
  };
  // The limits y -> 0 and y -> infinity.
  {
    const double wk = W ? std::exp(-(W->nu() != 0 ? (W->nu() > 0 ? -kInf : kInf) : W->log_bode_gain())) : 1.0;
    if (L.nu() >= 0) {
      const double l0 = L.nu() > 0 ? 0.0 : std::exp(L.log_bode_gain()) * (L.bode_gain_negative() ? -1.0 : 1.0);
      const double v = std::abs(1.0 + l0) * wk;
      if (v < best.value) best = {v, 0.0, false, true};
    }
    const Zpk& z = L.zpk();
    double winf = 1.0;
    if (W) winf = W->relative_degree() < 0 ? kInf : std::exp(-W->zpk().log_gain);
    double v = kInf;
    if (L.relative_degree() < 0) {
      v = 1.0 * winf;
    } else if (L.relative_degree() == 0) {
      const double k = std::exp(z.log_gain);
      v = (L.delay_s() > 0.0 ? std::abs(k - 1.0) : std::abs(1.0 + (z.negative ? -k : k))) * winf;
    }
    if (v < best.value) best = {v, kInf, true, true};
  }
  const Domain d = domain_of(L);
  std::priority_queue<Node> q;
  for (const auto& [l, h] : d.pieces) {
    consider(l);
    consider(h);
    // Start from a few decades each, so that the first bounds mean something.
    double a = l;
    while (a < h) {
      const double b = std::min(h, a * 10.0);
      consider(std::sqrt(a * b));
      q.push({bound(a, b), a, b});
      a = b;
    }
  }
  // Branch and bound to a relative gap of 1e-6 (first-order bounds make a smooth minimum cost
  // O(1/sqrt(gap)) intervals, so a tight gap is left to the polish), then every cluster of
  // intervals still able to beat the best point is polished by golden section in ln y: each
  // holds one smooth local minimum, and the best of them is the minimum to full precision.
  int iterations = 0;
  while (!q.empty()) {
    const Node n = q.top();
    if (n.bound >= best.value * (1.0 - 1e-11)) break;
    q.pop();
    if (++iterations > 50000) {
      best.complete = false;
      break;
    }
    if (n.h - n.l <= 1e-15 * n.h) continue;
    const double m = split(n.l, n.h);
    consider(m);
    q.push({bound(n.l, m), n.l, m});
    q.push({bound(m, n.h), m, n.h});
  }
  std::vector<std::pair<double, double>> open;
  while (!q.empty()) {
    const Node n = q.top();
    q.pop();
    if (n.bound >= best.value) break;
    open.emplace_back(n.l, n.h);
  }
  if (!best.at_infinity && best.y > 0.0) open.emplace_back(best.y * (1.0 - 1e-6), best.y * (1.0 + 1e-6));
  std::sort(open.begin(), open.end());
  std::vector<std::pair<double, double>> clusters;
  for (const auto& iv : open) {
    if (!clusters.empty() && iv.first <= clusters.back().second * (1.0 + 1e-12))
      clusters.back().second = std::max(clusters.back().second, iv.second);
    else
      clusters.push_back(iv);
  }
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  for (const auto& [lo, hi] : clusters) {
    if (!(lo > 0.0) || !std::isfinite(hi)) continue;
    double a = std::log(lo), b = std::log(hi);
    auto f = [&](double u) { return value(std::exp(u)); };
    double c = b - g * (b - a), e = a + g * (b - a);
    double fc = f(c), fe = f(e);
    for (int i = 0; i < 100 && b - a > 1e-16 * std::max(1.0, std::abs(a)); ++i) {
      if (fc < fe) b = e, e = c, fe = fc, c = b - g * (b - a), fc = f(c);
      else a = c, c = e, fc = fe, e = a + g * (b - a), fe = f(e);
    }
    consider(std::exp(0.5 * (a + b)));
    consider(std::exp(c));
    consider(std::exp(e));
  }
  return best;
}

double grid_min_return_difference(const AxisLoop& L, const AxisLoop* W, double y0, double y1, int n) {
  double best = kInf;
  for (int i = 0; i < n; ++i) {
    const double y = y0 * std::pow(y1 / y0, static_cast<double>(i) / (n - 1));
    double v = std::abs(1.0 + L.value(y));
    if (W) v *= std::exp(-W->log_mag(y));
    best = std::min(best, v);
  }
  return best;
}

}  // namespace loopsmith::lti
