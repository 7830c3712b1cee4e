#include "loopsmith/lti/margins.hpp"

#include "loopsmith/units.hpp"

#include <algorithm>
#include <fmt/format.h>
#include <cassert>
#include <cmath>
#include <numbers>
#include <optional>
#include <span>

#include "loopsmith/lti/axis_search.hpp"
#include "loopsmith/lti/real_roots.hpp"
#include "loopsmith/lti/state_space.hpp"

namespace loopsmith::lti {
namespace {


// Ascending coefficient vectors in x = y^2: small and short-lived, so kept inline (a loop of
// degree up to 20 never touches the heap here; larger ones fall back to it).
class Vec {
 public:
  Vec() = default;
  Vec(std::size_t n, double v) { assign(n, v); }
  Vec(const Vec& o) { copy_from(o); }
  Vec& operator=(const Vec& o) {
    if (this != &o) copy_from(o);
    return *this;
  }
  void assign(std::size_t n, double v) {
    reserve(n);
    n_ = n;
    std::fill(p_, p_ + n_, v);
  }
  void resize(std::size_t n, double v) {
    if (n > n_) {
      reserve(n);
      std::fill(p_ + n_, p_ + n, v);
    }
    n_ = n;
  }
  std::size_t size() const noexcept { return n_; }
  bool empty() const noexcept { return n_ == 0; }
  double& operator[](std::size_t i) noexcept { return p_[i]; }
  double operator[](std::size_t i) const noexcept { return p_[i]; }
  const double* begin() const noexcept { return p_; }
  const double* end() const noexcept { return p_ + n_; }
  std::span<const double> span() const noexcept { return {p_, n_}; }

 private:
  static constexpr std::size_t kInline = 48;
  void reserve(std::size_t n) {
    if (n <= cap_) return;
    std::vector<double> h(n, 0.0);
    std::copy(p_, p_ + n_, h.begin());
    heap_ = std::move(h);
    p_ = heap_.data();
    cap_ = n;
  }
  void copy_from(const Vec& o) {
    reserve(o.n_);
    n_ = o.n_;
    std::copy(o.p_, o.p_ + o.n_, p_);
  }
  double inline_[kInline];
  std::vector<double> heap_;
  double* p_ = inline_;
  std::size_t n_ = 0;
  std::size_t cap_ = kInline;
};

// P(jy) = E(x) + j y O(x): E_m = (-1)^m p_{2m}, O_m = (-1)^m p_{2m+1}.
void split(const double* p, int n, Vec& e, Vec& o) {
  e.assign(static_cast<std::size_t>(n / 2 + 1), 0.0);
  o.assign(static_cast<std::size_t>(n >= 1 ? (n - 1) / 2 + 1 : 0), 0.0);
  for (int k = 0; k <= n; ++k) {
    const double sign = ((k / 2) % 2 == 0) ? 1.0 : -1.0;
    if (k % 2 == 0)
      e[static_cast<std::size_t>(k / 2)] = sign * p[k];
    else
      o[static_cast<std::size_t>(k / 2)] = sign * p[k];
  }
}

void split(const Polynomial& p, Vec& e, Vec& o) { split(p.ascending().data(), p.degree(), e, o); }

// r += s * a * b (shifted by `shift` powers of x)
void add_product(Vec& r, const Vec& a, const Vec& b, double s, std::size_t shift = 0) {
  if (a.empty() || b.empty()) return;
  const std::size_t need = a.size() + b.size() - 1 + shift;
  if (r.size() < need) r.resize(need, 0.0);
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = 0; j < b.size(); ++j) r[i + j + shift] += s * a[i] * b[j];
}

// |P(jy)|^2 = E^2 + x O^2
Vec squared_magnitude(const Vec& e, const Vec& o) {
  Vec r;
  add_product(r, e, e, 1.0);
  add_product(r, o, o, 1.0, 1);
  return r;
}

Vec derivative(const Vec& a) {
  if (a.size() <= 1) return {};
  Vec d(a.size() - 1, 0.0);
  for (std::size_t k = 1; k < a.size(); ++k) d[k - 1] = static_cast<double>(k) * a[k];
  return d;
}

double leading(const Vec& a, int* degree) {
  int n = static_cast<int>(a.size()) - 1;
  while (n >= 0 && a[static_cast<std::size_t>(n)] == 0.0) --n;
  *degree = n;
  return n >= 0 ? a[static_cast<std::size_t>(n)] : 0.0;
}

struct Axis {
  bool w_plane = false;
  double T = 0.0;
  // y (w or tan(wT/2)) -> w [rad/s]
  double to_w(double y) const { return w_plane ? 2.0 / T * std::atan(y) : y; }
  double w_at_infinity() const { return w_plane ? std::numbers::pi / T : Margins::kInf; }
};

double wrap_deg(double a) {
  // (-180, 180]
  a = std::fmod(a, 360.0);
  if (a > 180.0) a -= 360.0;
  if (a <= -180.0) a += 360.0;
  return a;
}

double horner(const Vec& p, double x) {
  double v = 0.0;
  for (std::size_t k = p.size(); k-- > 0;) v = v * x + p[k];
  return v;
}

Vec abs_of(const Vec& p) {
  Vec r = p;
  for (std::size_t k = 0; k < r.size(); ++k) r[k] = std::abs(r[k]);
  return r;
}

// p(x), p'(x) and p''(x) / 2, by Horner.
struct Taylor2 {
  double v, d1, d2;
};
Taylor2 taylor2(const Vec& p, double x) {
  double v = 0.0, d1 = 0.0, d2 = 0.0;
  for (std::size_t k = p.size(); k-- > 0;) {
    d2 = d2 * x + d1;
    d1 = d1 * x + v;
    v = v * x + p[k];
  }
  return {v, d1, d2};
}

// p(x) > 0 beyond its rounding error (mag: the magnitudes p's coefficients came from).
bool certainly_positive(const Vec& p, const Vec& mag, double x) {
  const double v = horner(p, x);
  const double bound = horner(mag, std::abs(x));
  return v > 8.0 * static_cast<double>(p.size() + 2) * std::numeric_limits<double>::epsilon() * bound;
}

// No root of p in (lo, hi) (hi may be infinite), p > 0 at lo: Descartes' rule on the interval,
// subdivided while it is inconclusive, `depth` times at most (a complex pair near the axis
// makes a wide interval's count 2 without a real root in it).
bool no_roots_in(const Vec& p, const Vec& mag, double lo, double hi, int depth) {
  const int c = certified_root_bound(p.span(), lo, hi, mag.span());
  if (c == 0) return true;
  if (c < 0 || c % 2 == 1 || depth == 0) return false;  // (odd: a root is there)
  const double m = !std::isfinite(hi) ? 4.0 * lo : (lo > 0.0 ? std::sqrt(lo * hi) : 0.25 * hi);
  return certainly_positive(p, mag, m) && no_roots_in(p, mag, lo, m, depth - 1) && no_roots_in(p, mag, m, hi, depth - 1);
}

// The log-derivative of R = a / b at x, (ln R)' = a'/a - b'/b, and its derivative: where a and b
// are positive (x > 0 off their roots), of the sign of R' and of st = a'b - ab'.
struct Stationarity {
  double value, slope;
};
Stationarity stationarity(const Vec& a, const Vec& b, double x) {
  const auto [a0, a1, a2] = taylor2(a, x);
  const auto [b0, b1, b2] = taylor2(b, x);
  // R'/R = a'/a - b'/b, of the sign of st where a, b > 0, and far closer to linear than st
  // (Newton converges on it in a few steps).
  const double ia = 1.0 / a0, ib = 1.0 / b0;
  const double ga = a1 * ia, gb = b1 * ib;
  return {ga - gb, (2.0 * a2 * ia - ga * ga) - (2.0 * b2 * ib - gb * gb)};
}

// The local minimum of R = a / b next to x0 > 0 (the stationary point downhill from it), or NaN.
double local_minimum(const Vec& a, const Vec& b, double x0) {
  constexpr double kNone = std::numeric_limits<double>::quiet_NaN();
  if (!(x0 > 0.0 && std::isfinite(x0))) return kNone;
  // Bracket the sign change of (ln R)' (- to +: a minimum of R), stepping downhill from x0 by
  // factors 1.1, 1.5, 3, 10, 100, 1e4, 1e8 (the minimum of |1 + L| sits near a crossover, not
  // always at it).
  const double s0 = stationarity(a, b, x0).value;
  double x = x0;
  if (s0 != 0.0) {
    const bool up = s0 < 0.0;
    double lo = x0, hi = x0, near = x0;
    bool bracketed = false;
    for (const double f : {1.1, 1.5, 3.0, 10.0, 100.0, 1e4, 1e8}) {
      const double far = up ? x0 * f : x0 / f;
      const double sf = stationarity(a, b, far).value;
      if ((sf > 0.0) == up && sf != 0.0) {
        lo = up ? near : far;
        hi = up ? far : near;
        bracketed = true;
        break;
      }
      near = far;
    }
    if (!bracketed) return kNone;
    // Newton on (ln R)' in ln x inside the bracket (bisecting it geometrically where a step
    // leaves it), to 1e-10 in x: R is flat there, so 1e-20 in R.
    x = std::sqrt(lo * hi);
    for (int it = 0; it < 100; ++it) {
      const Stationarity sx = stationarity(a, b, x);
      if (sx.value == 0.0) break;
      (sx.value < 0.0 ? lo : hi) = x;
      const double den = sx.value + x * sx.slope;  // d/d(ln x) of x (ln R)'
      const double r = sx.value / den;
      // x e^-r (its series where r is small: any such map converges the same, quadratically)
      double next = std::abs(r) < 0.25 ? x * (1.0 - r * (1.0 - r * (0.5 - r / 6.0))) : x * std::exp(-std::clamp(r, -1.0, 1.0));
      if (!(next > lo && next < hi)) next = std::sqrt(lo * hi);
      const bool done = std::abs(next - x) <= 1e-10 * x || hi - lo <= 1e-10 * x;
      x = next;
      if (done) break;
    }
  }
  return x;
}

// Whether x > 0 is R's global minimum over x > 0, certified (see ratio_minimum): with mu just
// under R(x), F = a - mu b > 0 near x by its Taylor expansion and elsewhere by Descartes' rule.
bool certified_global(const Vec& a, const Vec& b, double x) {
  if (!(x > 0.0 && std::isfinite(x))) return false;
  const double bx = horner(b, x);
  if (!(bx > 0.0)) return false;
  const double mu = horner(a, x) / bx * (1.0 - 1e-9);
  if (!(mu > 0.0)) return false;
  Vec f = a, mag = abs_of(a);
  if (f.size() < b.size()) f.resize(b.size(), 0.0), mag.resize(b.size(), 0.0);
  for (std::size_t k = 0; k < b.size(); ++k) {
    f[k] -= mu * b[k];
    mag[k] += mu * std::abs(b[k]);
  }
  // F > 0 on [x - d, x + d], d = 1e-3 x, from its Taylor expansion at x: F0 + F1 t + F2 t^2 with
  // the cubic remainder bounded by M3 |t|^3 (M3: the third derivative over 6 at x + d on the
  // coefficients' moduli, the largest it can be on the interval), so F >= F0 + F1 t + c2 t^2 with
  // c2 = F2 - M3 d, at least F0 - F1^2 / (4 c2). (F1 = (R - mu) b' is tiny where R is stationary.)
  const double d = 1e-3 * x, xl = x - d, xr = x + d;
  const auto [f0, f1, f2] = taylor2(f, x);
  double m3 = 0.0;
  for (std::size_t k = f.size(); k-- > 3;) {
    const double kk = static_cast<double>(k);
    m3 = m3 * xr + kk * (kk - 1.0) * (kk - 2.0) / 6.0 * std::abs(f[k]);
  }
  const double c2 = f2 - m3 * d;
  const double tol = 8.0 * static_cast<double>(f.size() + 2) * std::numeric_limits<double>::epsilon();
  if (!(c2 > 0.0) || !(f0 - f1 * f1 / (4.0 * c2) > tol * horner(mag, x))) return false;
  return no_roots_in(f, mag, 0.0, xl, 4) && no_roots_in(f, mag, xr, Margins::kInf, 4);
}

// Route 1 of ratio_minimum: the local minimum next to the best candidate, certified global; where
// it is not (another local minimum is lower), the lowest of those next to the other candidates,
// certified. `best` is updated where this answers (true).
bool fast_minimum(const Vec& a, const Vec& b, std::span<const double> y_candidates, RatioMinimum& best) {
  const auto value = [&](double x) { return horner(a, x) / horner(b, x); };
  double x = local_minimum(a, b, best.y * best.y);
  double vx = x == x ? value(x) : Margins::kInf;
  if (!certified_global(a, b, x)) {
    const double tried = x;
    for (const double y : y_candidates) {
      if (y == best.y) continue;
      const double xk = local_minimum(a, b, y * y);
      if (xk == xk) {
        const double vk = value(xk);
        if (vk < vx) x = xk, vx = vk;
      }
    }
    if (x == tried || !certified_global(a, b, x)) return false;
  }
  const double v = std::sqrt(std::max(0.0, vx));
  if (v < best.value) best = {v, std::sqrt(x), false};
  return true;
}

// min_ratio_on_axis on the squared magnitudes a = |top(jy)|^2 and b = |bottom(jy)|^2 in x = y^2.
RatioMinimum ratio_minimum(const Vec& a, const Vec& b, std::span<const double> y_candidates) {
  RatioMinimum best{Margins::kInf, Margins::kNaN, false};
  auto consider = [&](double y) {
    const double bv = horner(b, y * y);
    if (!(bv > 0.0)) return;
    const double v = std::sqrt(std::max(0.0, horner(a, y * y)) / bv);
    if (v < best.value) best = {v, y, false};
  };
  consider(0.0);
  for (double y : y_candidates) consider(y);
  if (!(best.value < Margins::kInf)) {
    // No usable candidate: a coarse look over eight decades gives a starting bound.
    for (double e = -3.0; e <= 5.0; e += 0.5) consider(std::pow(10.0, e));
  }
  // The global minimum of R = a / b over x = y^2 > 0, by the first of three routes that answers:
  // 1. the minimum next to the best candidate (or the lowest next to the others), certified
  //    global (fast_minimum);
  // 2. with mu = the best value seen, the roots of F = a - mu b bound the intervals where
  //    R < mu; in each, Descartes' test on the stationarity polynomial st = a'b - ab' says
  //    whether it holds a single stationary point (then one bracketed solve finds it, and it
  //    is the interval's minimum);
  // 3. every stationary point isolated (where route 2 cannot tell, or R < mu reaches x = inf).
  if (!(best.value < Margins::kInf && fast_minimum(a, b, y_candidates, best))) {
    Vec st;
    add_product(st, derivative(a), b, 1.0);
    add_product(st, a, derivative(b), -1.0);
    const std::size_t nmax = 2 * std::max(a.size(), b.size()) + 2;
    Vec roots_buf(nmax, 0.0);
    std::span<double> roots(&roots_buf[0], roots_buf.size());
    bool general = !(best.value < Margins::kInf);
    if (!general) {
      const double mu = best.value * best.value * (1.0 - 1e-12);
      Vec f = a;
      if (f.size() < b.size()) f.resize(b.size(), 0.0);
      for (std::size_t k = 0; k < b.size(); ++k) f[k] -= mu * b[k];
      const int nf = positive_real_roots(f.span(), roots);
      double lo = 0.0;
      std::pair<double, double> below[64];
      int nbelow = 0;
      for (int i = 0; i <= nf && !general; ++i) {
        const double hi = i < nf ? roots[static_cast<std::size_t>(i)] : Margins::kInf;
        const double mid = i < nf ? (lo > 0.0 ? std::sqrt(lo * hi) : 0.5 * hi) : 2.0 * lo + 1.0;
        if (horner(f, mid) < 0.0) {
          if (i == nf || nbelow == 64)
            general = true;  // R < mu up to infinity (or too many pieces)
          else
            below[nbelow++] = {lo, hi};
        }
        lo = hi;
      }
      for (int i = 0; i < nbelow && !general; ++i) {
        if (descartes_bound(st.span(), below[i].first, below[i].second) == 1) {
          consider(std::sqrt(bracketed_root(st.span(), below[i].first, below[i].second)));
        } else {
          general = true;
        }
      }
    }
    if (general) {
      const int nr = positive_real_roots(st.span(), roots);
      for (int i = 0; i < nr; ++i) consider(std::sqrt(roots[static_cast<std::size_t>(i)]));
    }
  }
  int da = 0;
  int db = 0;
  const double la = leading(a, &da);
  const double lb = leading(b, &db);
  const double v_inf = da < db ? 0.0 : (da == db ? std::sqrt(la / lb) : Margins::kInf);
  if (v_inf < best.value) best = {v_inf, Margins::kInf, true};
  return best;
}

// is_hurwitz on ascending coefficients p[0..n], p[n] != 0.
bool hurwitz(const double* p, int n) {
  if (n < 0) return false;
  if (n == 0) return true;
  const double sgn = p[n] > 0.0 ? 1.0 : -1.0;
  for (int k = 0; k <= n; ++k)
    if (!(sgn * p[k] > 0.0)) return false;  // necessary condition, also rejects NaN
  if (n <= 2) return true;

  // Routh array, two rows at a time (descending powers).
  const std::size_t w = static_cast<std::size_t>(n / 2 + 1);
  Vec rows(3 * w, 0.0);
  double* r0 = &rows[0];
  double* r1 = r0 + w;
  double* r2 = r1 + w;
  for (int k = 0; k <= n; ++k) (k % 2 == 0 ? r0 : r1)[k / 2] = sgn * p[n - k];
  bool uncertain = false;
  for (int row = 2; row <= n; ++row) {
    double rmax = 0.0;
    for (std::size_t j = 0; j < w; ++j) rmax = std::max(rmax, std::abs(r1[j]));
    if (!(r1[0] > 0.0)) return false;
    if (r1[0] < 1e-9 * rmax) uncertain = true;
    const double ratio = r0[0] / r1[0];
    for (std::size_t j = 0; j + 1 < w; ++j) r2[j] = r0[j + 1] - ratio * r1[j + 1];
    r2[w - 1] = 0.0;
    double* const t = r0;
    r0 = r1;
    r1 = r2;
    r2 = t;
  }
  if (!(r1[0] > 0.0)) return false;
  if (!uncertain) return true;
  for (const auto& r : Polynomial::from_ascending(std::vector<double>(p, p + n + 1)).roots())
    if (!(r.real() < 0.0)) return false;
  return true;
}

}  // namespace

RatioMinimum min_ratio_on_axis(const Polynomial& top, const Polynomial& bottom, std::span<const double> y_candidates) {
  Vec et, ot, eb, ob;
  split(top, et, ot);
  split(bottom, eb, ob);
  return ratio_minimum(squared_magnitude(et, ot), squared_magnitude(eb, ob), y_candidates);
}

bool is_hurwitz(const Polynomial& p) { return hurwitz(p.ascending().data(), p.degree()); }

namespace {

constexpr double kLn10 = 2.302585092994046;

double db_of(double log_mag) { return 20.0 * log_mag / kLn10; }

// The Nyquist count on the shifted axis Re lambda = -eps: Z = N + P, the closed-loop poles with
// Re > -eps, N the clockwise encirclements of -1, P the open-loop poles with Re > -eps.
// Crossings of the ray (-inf, -1) at y > 0 count twice (the mirrored half of the contour), at
// y = 0 and at y = infinity once; clockwise when the phase falls there. Returns false when the
// count cannot be made (the curve through -1, a tangency, a biproper loop with a delay).
bool nyquist_count(const Zpk& l, double eps, int* Z, std::string* why) {
  Zpk s = l;
  for (auto& r : s.zeros) r += eps;
  for (auto& r : s.poles) r += eps;
  if (!s.sampled()) s.log_gain += eps * s.delay_s;
  int P = 0;
  for (const auto& p : s.poles) P += p.real() > 0.0;
  const AxisLoop S(s);
  if (s.delay_s > 0.0 && S.relative_degree() == 0) {
    *why = "a biproper loop with a delay (a neutral closed loop) has no Nyquist count here";
    return false;
  }
  int N = 0;
  auto count = [&](double y, int weight) {
    const double d = S.dphase(y);
    if (d == 0.0 || !std::isfinite(d)) return false;
    N += d < 0.0 ? weight : -weight;
    return true;
  };
  const auto pts = negative_real_points(S, 0.0);  // only where |L| can exceed 1
  if (!pts.complete || pts.truncated) {
    *why = "the Nyquist curve's crossings of the negative real axis could not all be resolved";
    return false;
  }
  for (const double y : pts.y) {
    const double g = S.log_mag(y);
    if (std::abs(g) <= 1e-12) {
      *why = "the Nyquist curve passes through -1";
      return false;
    }
    if (g > 0.0 && !count(y, 2)) {
      *why = "the Nyquist curve is tangent to the negative real axis";
      return false;
    }
  }
  // y = 0: L(0) = K, real (no root is on the shifted axis).
  if (S.bode_gain_negative() && S.log_bode_gain() > 0.0 && !count(0.0, 1)) {
    *why = "the Nyquist curve is tangent to the negative real axis at w = 0";
    return false;
  }
  // y = infinity: L(inf) = k when biproper.
  if (S.relative_degree() == 0 && s.negative && s.log_gain > 0.0 && !count(1e6 * S.max_root_modulus(), 1)) {
    *why = "the Nyquist curve is tangent to the negative real axis at the end of the axis";
    return false;
  }
  *Z = N + P;
  if (*Z < 0) {
    *why = "the Nyquist count came out negative";
    return false;
  }
  return true;
}

void disagree(Margins& m, const std::string& what) {
  if (m.verified) m.disagreement = what;
  else m.disagreement += "; " + what;
  m.verified = false;
}

// The figures against a plain log grid of the frequency response: every sign change of ln|L|
// between two grid points must hold a reported gain crossover, every odd multiple of pi that the
// phase passes must hold a reported phase crossover (where |L| >= the floor at both ends of the
// grid interval), and no grid point
// may have |1 + L| below the reported minimum.
void verify_on_grid(const AxisLoop& L, const Zpk& l, double floor, const std::vector<double>& gain_y,
                    const std::vector<double>& phase_y, double min_rd, Margins& m) {
  // 300 points log spaced from 1e-3 of the smallest root to 1e3 of the largest; each point's
  // ln|L| and phase computed once and used for all three checks.
  const double y0 = L.min_root_modulus() * 1e-3, y1 = L.max_root_modulus() * 1e3;
  const int n = 300;
  std::vector<double> ys(static_cast<std::size_t>(n));
  const double ratio = std::pow(y1 / y0, 1.0 / (n - 1));
  ys[0] = y0;
  for (int i = 1; i < n; ++i) ys[static_cast<std::size_t>(i)] = ys[static_cast<std::size_t>(i - 1)] * ratio;
  double grid = std::abs(1.0 + std::polar(std::exp(L.log_mag(y0)), L.phase(y0)));
  auto singular_between = [&](double a, double b) {
    for (double s : L.axis_singularities())
      if (s >= a && s <= b) return true;
    return false;
  };
  auto found_in = [](const std::vector<double>& v, double a, double b) {
    int c = 0;
    for (double y : v) c += y >= a * (1 - 1e-12) && y <= b * (1 + 1e-12);
    return c;
  };
  double g_prev = L.log_mag(ys[0]), p_prev = L.phase(ys[0]);
  for (int i = 1; i < n; ++i) {
    const double a = ys[static_cast<std::size_t>(i - 1)], b = ys[static_cast<std::size_t>(i)];
    const double g = L.log_mag(b), p = L.phase(b);
    grid = std::min(grid, std::abs(1.0 + std::polar(std::exp(g), p)));
    if (!singular_between(a, b)) {
      if ((g > 0.0) != (g_prev > 0.0) && found_in(gain_y, a, b) == 0)
        disagree(m, fmt::format("|L| crosses 1 between {:.6g} and {:.6g} rad/s on a grid, where the exact search found no "
                                "gain crossover",
                                l.w_of(a), l.w_of(b)));
      const long crossed = std::abs(static_cast<long>(std::floor((p - std::numbers::pi) / (2 * std::numbers::pi))) -
                                    static_cast<long>(std::floor((p_prev - std::numbers::pi) / (2 * std::numbers::pi))));
      // Crossings are reported where |L| >= the floor (a delayed loop's are endless): an interval
      // with both ends above it must hold all it crosses; one that straddles it is where the
      // -120 dB line is drawn, and is not counted.
      if (crossed > found_in(phase_y, a, b) && std::min(g, g_prev) >= floor)
        disagree(m, fmt::format("the phase passes -180 deg between {:.6g} and {:.6g} rad/s on a grid, more often than "
                                "the exact search found",
                                l.w_of(a), l.w_of(b)));
    }
    g_prev = g;
    p_prev = p;
  }
  for (double y : gain_y)
    if (!(std::abs(L.log_mag(y)) <= 1e-8))
      disagree(m, fmt::format("the gain crossover at {:.6g} rad/s has |L| = {:.6g}", l.w_of(y), std::exp(L.log_mag(y))));
  if (grid < min_rd * (1.0 - 1e-9))
    disagree(m, fmt::format("a grid finds |1 + L| = {:.9g}, below the exact minimum {:.9g}", grid, min_rd));
}

}  // namespace

StabilityVerdict closed_loop_stability(const Zpk& l) {
  StabilityVerdict v;
  const AxisLoop L(l);
  const double eps = 1e-9 * L.min_root_modulus();
  int Z = 0;
  std::string why;
  if (l.delay_s > 0.0 && !l.sampled()) {
    const bool counted = nyquist_count(l, eps, &Z, &why);
    v.stable = counted && Z == 0;
    if (!counted) v.verified = false, v.disagreement = "closed-loop stability: " + why;
    return v;
  }
  // The eigenvalues of the closed loop (a pole within eps of the axis is not stable).
  std::vector<std::complex<double>> cl;
  const bool proper = closed_loop_poles(l, &cl);
  bool stable = proper;
  for (const auto& p : cl) stable = stable && p.real() < -eps;
  v.stable = stable;
  // Beside them, cheaply, Routh-Hurwitz on the characteristic polynomial of a low-degree loop;
  // when the two differ (or the loop is not low-degree), the Nyquist count decides whether the
  // eigenvalues stand.
  if (l.degree() <= 12 && !l.is_zero()) {
    const ExpandedLoop e = expand(l);
    if (std::abs(e.log_ratio) < 600.0) {
      const Polynomial S = e.den + e.num * (std::exp(e.log_ratio) * (e.negative ? -1.0 : 1.0));
      const bool routh = S.degree() == std::max(e.num.degree(), e.den.degree()) && is_hurwitz(S);
      if (routh == stable) return v;
    }
  }
  if (!nyquist_count(l, eps, &Z, &why)) {
    v.verified = false;
    v.disagreement = "closed-loop stability: " + why;
  } else if ((Z == 0) != stable) {
    v.verified = false;
    v.disagreement = fmt::format("closed-loop stability: the closed loop's eigenvalues say {}, the Nyquist count says "
                                 "{} closed-loop pole(s) in the right half plane",
                                 stable ? "stable" : "unstable", Z);
  }
  return v;
}

namespace {

// The crossings as the certified searches find them (lti/axis_search.hpp).
struct Crossings {
  std::vector<double> gain_y, phase_y;
  bool complete = true;
};

Crossings certified_crossings(const AxisLoop& L, double floor) {
  Crossings c;
  const AxisPoints gp = unit_gain_points(L);
  const AxisPoints pp = negative_real_points(L, floor, 10000);
  c.gain_y = gp.y;
  c.phase_y = pp.y;
  c.complete = gp.complete && pp.complete;
  return c;
}

// The crossings from the expanded polynomials in x = y^2 (a low-degree, delay-free loop: the
// common case, and fast), each polished on the factored form and the whole set checked there:
// ln|L| must change sign across each gain crossing and nowhere between them, the phase must pass
// one odd multiple of pi across each phase crossing and none between. False: the polynomials
// lost the digits; the certified searches are used instead.
bool polynomial_crossings(const ExpandedLoop& e, const AxisLoop& L, Crossings* out) {
  if (!(std::abs(e.log_ratio) < 600.0)) return false;
  const Polynomial N = e.num * (std::exp(e.log_ratio) * (e.negative ? -1.0 : 1.0));
  const Polynomial& D = e.den;
  Vec en, on, ed, od;
  split(N, en, on);
  split(D, ed, od);
  const int n = std::max(N.degree(), D.degree());
  Vec buf(static_cast<std::size_t>(4 * n + 4), 0.0);
  std::span<double> roots(&buf[0], buf.size());
  Crossings c;
  // |N|^2 - |D|^2 and Im(N conj D) / y, polynomials in x.
  Vec g = squared_magnitude(en, on);
  const Vec md = squared_magnitude(ed, od);
  if (g.size() < md.size()) g.resize(md.size(), 0.0);
  for (std::size_t k = 0; k < md.size(); ++k) g[k] -= md[k];
  int nr = positive_real_roots(g.span(), roots);
  for (int i = 0; i < nr; ++i) c.gain_y.push_back(e.scale * std::sqrt(roots[static_cast<std::size_t>(i)]));
  Vec h;
  add_product(h, on, ed, 1.0);
  add_product(h, en, od, -1.0);
  nr = positive_real_roots(h.span(), roots);
  for (int i = 0; i < nr; ++i) {
    const double y = e.scale * std::sqrt(roots[static_cast<std::size_t>(i)]);
    if (L.value(y).real() < 0.0) c.phase_y.push_back(y);  // Im L = 0 with Re L < 0
  }
  // Polish on the factored form: Newton, which must barely move.
  for (double& y : c.gain_y) {
    for (int it = 0; it < 3; ++it) {
      const double d = L.dlog_mag(y);
      if (d == 0.0) return false;
      const double step = L.log_mag(y) / d;
      if (!(std::abs(step) <= 1e-6 * y)) return false;
      y -= step;
    }
  }
  for (double& y : c.phase_y) {
    const double t = std::numbers::pi * (2.0 * std::round((L.phase(y) - std::numbers::pi) / (2.0 * std::numbers::pi)) + 1.0);
    for (int it = 0; it < 3; ++it) {
      const double d = L.dphase(y);
      if (d == 0.0) return false;
      const double step = (L.phase(y) - t) / d;
      if (!(std::abs(step) <= 1e-6 * y)) return false;
      y -= step;
    }
  }
  std::sort(c.gain_y.begin(), c.gain_y.end());
  std::sort(c.phase_y.begin(), c.phase_y.end());
  // The set checked: sample points at the ends and between consecutive crossings.
  const double y_lo = 1e-9 * L.min_root_modulus(), y_hi = 1e9 * L.max_root_modulus();
  auto samples = [&](const std::vector<double>& v) {
    std::vector<double> s{y_lo};
    for (std::size_t i = 0; i + 1 < v.size(); ++i) s.push_back(std::sqrt(v[i] * v[i + 1]));
    s.push_back(y_hi);
    return s;
  };
  if (c.gain_y.empty()) {
    if ((L.log_mag(y_lo) > 0.0) != (L.log_mag(y_hi) > 0.0)) return false;
  } else {
    const auto s = samples(c.gain_y);
    for (std::size_t i = 0; i + 1 < s.size(); ++i)
      if (!(s[i] < c.gain_y[i] && c.gain_y[i] < s[i + 1])) return false;
    for (std::size_t i = 0; i + 1 < s.size(); ++i)
      if ((L.log_mag(s[i]) > 0.0) == (L.log_mag(s[i + 1]) > 0.0)) return false;
  }
  {
    auto turns = [](double p) { return std::floor((p - std::numbers::pi) / (2.0 * std::numbers::pi)); };
    const auto s = samples(c.phase_y);
    std::vector<double> p;
    for (double y : s) p.push_back(L.phase(y));
    // Near the ends the phase may sit on a multiple of pi (a double integrator): those ends
    // are left out of the count, as the certified search leaves the tails' limits out.
    auto near_target = [](double v) { return std::abs(std::remainder(v - std::numbers::pi, 2.0 * std::numbers::pi)) < 1e-7; };
    for (std::size_t i = 0; i + 1 < s.size(); ++i) {
      if ((i == 0 && near_target(p[0])) || (i + 2 == s.size() && near_target(p.back()))) continue;
      const double crossed = std::abs(turns(p[i + 1]) - turns(p[i]));
      if (crossed != (c.phase_y.empty() ? 0.0 : 1.0)) return false;
    }
  }
  *out = std::move(c);
  return true;
}

// min |1 + L| / |W| from the expanded polynomials on one variable mu = lambda / scale:
// |D_L + N_L| |D_W| / (|D_L| |N_W|) (W = 1: |D + N| / |D|) in x = y^2, the candidates as seeds,
// the point polished on the factored forms by a secant on the slope of (|1 + L| / |W|)^2 and
// the value taken there. False: the polynomial value and the factored one disagree (lost
// digits), and the certified search is left to decide.
bool polynomial_minimum(const ExpandedLoop& e, const AxisLoop& L, const Zpk* w, const AxisLoop* W,
                        const std::vector<double>& candidates_y, AxisMinimum* out) {
  if (!(std::abs(e.log_ratio) < 600.0)) return false;
  const Polynomial N = e.num * (std::exp(e.log_ratio) * (e.negative ? -1.0 : 1.0));
  Polynomial top = e.den + N, bottom = e.den;
  if (w) {
    const ExpandedLoop ew = expand(*w, e.scale);
    if (!(std::abs(ew.log_ratio) < 600.0)) return false;
    top = top * ew.den;
    bottom = bottom * (ew.num * (std::exp(ew.log_ratio) * (ew.negative ? -1.0 : 1.0)));
  }
  std::vector<double> candidates;
  for (double y : candidates_y) candidates.push_back(y / e.scale);
  const RatioMinimum m = min_ratio_on_axis(top, bottom, candidates);
  if (!(m.value < Margins::kInf)) return false;
  auto value = [&](double y) {
    const double d = std::abs(1.0 + L.value(y));
    return W ? d * std::exp(-W->log_mag(y)) : d;
  };
  const auto close = [&](double v) { return std::abs(v - m.value) <= 1e-6 * std::max(m.value, 1e-300); };
  if (m.at_infinity) {
    if (!close(value(1e9 * L.max_root_modulus()))) return false;
    *out = {m.value, Margins::kInf, true, true};
    return true;
  }
  double y = m.y * e.scale;
  if (y == 0.0) {
    if (!close(value(1e-9 * L.min_root_modulus()))) return false;
    *out = {m.value, 0.0, false, true};
    return true;
  }
  // d/dy of |1 + L|^2 / |W|^2 (up to the positive factor 1/|W|^2):
  // 2 Re(conj(1 + L) L (g' + j phi')) - 2 gW' |1 + L|^2.
  auto slope = [&](double v) {
    const std::complex<double> lv = L.value(v);
    double s = 2.0 * std::real(std::conj(1.0 + lv) * lv * std::complex<double>(L.dlog_mag(v), L.dphase(v)));
    if (W) s -= 2.0 * W->dlog_mag(v) * std::norm(1.0 + lv);
    return s;
  };
  double a = y * (1.0 - 1e-6), b = y * (1.0 + 1e-6);
  double fa = slope(a), fb = slope(b);
  if (fa < 0.0 && fb > 0.0) {
    for (int it = 0; it < 60 && b - a > 4.0 * std::numeric_limits<double>::epsilon() * b; ++it) {
      double x = a - fa * (b - a) / (fb - fa);
      if (!(x > a && x < b) || it % 3 == 2) x = 0.5 * (a + b);
      const double fx = slope(x);
      if (fx == 0.0) {
        a = b = x;
        break;
      }
      if (fx < 0.0) a = x, fa = fx;
      else b = x, fb = fx;
    }
    y = 0.5 * (a + b);
  }
  const double v = value(y);
  if (!close(v) || !(v <= std::min(value(a), value(b)) * (1.0 + 1e-12))) return false;
  *out = {v, y, false, true};
  return true;
}

// The margins chosen among the crossings (the header's rule) and the delay margin from them.
void choose_margins(Margins& m) {
  for (const auto& pc : m.phase_crossings)
    if (std::isnan(m.w_phase_crossover_rad_s) || std::abs(pc.gain_margin_db) < std::abs(m.gain_margin_db)) {
      m.gain_margin_db = pc.gain_margin_db;
      m.w_phase_crossover_rad_s = pc.w_rad_s;
    }
  for (const auto& gc : m.gain_crossings) {
    if (std::isnan(m.w_gain_crossover_rad_s) || std::abs(gc.phase_margin_deg) < std::abs(m.phase_margin_deg)) {
      m.phase_margin_deg = gc.phase_margin_deg;
      m.w_gain_crossover_rad_s = gc.w_rad_s;
    }
    if (gc.w_rad_s > 0.0) {
      double lag = std::fmod(gc.phase_margin_deg, 360.0);
      if (lag < 0.0) lag += 360.0;
      m.delay_margin_s = std::min(m.delay_margin_s, lag / kDegPerRad / gc.w_rad_s);
    }
  }
}

// A root x of p where p changes sign (a simple root, not a tangency).
bool simple_root(const Vec& p, double x) {
  const double a = horner(p, x * (1.0 - 1e-7)), b = horner(p, x * (1.0 + 1e-7));
  return (a < 0.0) != (b < 0.0) && a != 0.0 && b != 0.0;
}

}  // namespace

namespace {

// polynomial_margins of k num(mu) / den(mu), mu = lambda / scale, k = +-exp(log_ratio), from the
// ascending coefficients (num[nn] and den[nd] nonzero).
// Into m (its crossings' storage kept for the next loop); false where this route cannot answer.
bool margins_of_expansion(const double* num, int nn, const double* den, int nd, double log_ratio, bool negative,
                          double scale, Margins& m) {
  {
    auto gains = std::move(m.gain_crossings);
    auto phases = std::move(m.phase_crossings);
    gains.clear();
    phases.clear();
    m = Margins{};
    m.gain_crossings = std::move(gains);
    m.phase_crossings = std::move(phases);
  }
  if (!(std::abs(log_ratio) < 600.0) || nn < 0 || nd < 0) return false;
  const double k = std::exp(log_ratio) * (negative ? -1.0 : 1.0);  // N = k num
  const int n = std::max(nn, nd);
  if (nn > nd || n > 12) return false;
  const double n0 = k * num[0], d0 = den[0];
  if (n0 == 0.0 && d0 == 0.0) return false;  // a root at 0 on both sides
  Vec en, on, ed, od;
  split(num, nn, en, on);
  for (std::size_t i = 0; i < en.size(); ++i) en[i] *= k;
  for (std::size_t i = 0; i < on.size(); ++i) on[i] *= k;
  split(den, nd, ed, od);
  double buf[64];
  std::span<double> roots(buf, 4 * static_cast<std::size_t>(n) + 4);
  // L(jy) = N(jy) / D(jy) from the even and odd parts: P(jy) = E(y^2) + j y O(y^2).
  const auto at = [&](double y) {
    const double x = y * y;
    const std::complex<double> nv(horner(en, x), y * horner(on, x)), dv(horner(ed, x), y * horner(od, x));
    return nv * std::conj(dv) / std::norm(dv);
  };
  // |N|^2 - |D|^2 and Im(N conj D) / y in x = mu^2: their simple positive roots are the crossings.
  Vec g = squared_magnitude(en, on);
  const Vec md = squared_magnitude(ed, od);
  if (g.size() < md.size()) g.resize(md.size(), 0.0);
  for (std::size_t i = 0; i < md.size(); ++i) g[i] -= md[i];
  double seeds_buf[64];
  std::size_t n_seeds = 0;
  int nr = positive_real_roots(g.span(), roots);
  for (int i = 0; i < nr; ++i) {
    const double x = roots[static_cast<std::size_t>(i)];
    if (!simple_root(g, x)) return false;
    const double y = std::sqrt(x);
    seeds_buf[n_seeds++] = y;
    m.gain_crossings.push_back({scale * y, wrap_deg(180.0 + std::arg(at(y)) * kDegPerRad)});
  }
  if (n0 != 0.0 && d0 != 0.0 && n0 / d0 < 0.0) m.phase_crossings.push_back({0.0, -20.0 * std::log10(std::abs(n0 / d0))});
  Vec h;
  add_product(h, on, ed, 1.0);
  add_product(h, en, od, -1.0);
  nr = positive_real_roots(h.span(), roots);
  for (int i = 0; i < nr; ++i) {
    const double x = roots[static_cast<std::size_t>(i)];
    const double y = std::sqrt(x);
    const std::complex<double> v = at(y);
    if (!(v.real() < 0.0)) continue;
    if (!simple_root(h, x)) return false;
    seeds_buf[n_seeds++] = y;
    m.phase_crossings.push_back({scale * y, -20.0 * std::log10(std::abs(v))});
  }
  // The characteristic polynomial S = D + N, its even and odd parts the sums of theirs.
  Vec es = ed, os = od;
  for (std::size_t i = 0; i < en.size(); ++i) es[i] += en[i];
  for (std::size_t i = 0; i < on.size(); ++i) os[i] += on[i];
  const RatioMinimum r = ratio_minimum(squared_magnitude(es, os), md, {seeds_buf, n_seeds});
  if (!(r.value < Margins::kInf)) return false;
  m.ms_db = r.value > 0.0 ? -20.0 * std::log10(r.value) : Margins::kInf;
  m.w_ms_rad_s = r.at_infinity ? Margins::kInf : scale * r.y;
  choose_margins(m);
  // Routh-Hurwitz on the characteristic polynomial, of full degree.
  double s[13];
  for (int i = 0; i <= nd; ++i) s[i] = den[i] + (i <= nn ? k * num[i] : 0.0);
  m.closed_loop_stable = s[nd] != 0.0 && hurwitz(s, nd);
  if (!m.closed_loop_stable) m.delay_margin_s = 0.0;
  return true;
}

// The product of two ascending coefficient arrays into out (room for na + nb + 1), normalized to
// a largest modulus of 1; returns the log of the divisor (-inf for a zero product).
double normalized_product(const double* a, int na, const double* b, int nb, double* out) {
  std::fill(out, out + na + nb + 1, 0.0);
  for (int i = 0; i <= na; ++i)
    for (int j = 0; j <= nb; ++j) out[i + j] += a[i] * b[j];
  double m = 0.0;
  for (int i = 0; i <= na + nb; ++i) m = std::max(m, std::abs(out[i]));
  if (m == 0.0) return -Margins::kInf;
  const double inv = 1.0 / m;  // (as series() normalizes: the same coefficients to the bit)
  for (int i = 0; i <= na + nb; ++i) out[i] *= inv;
  return std::log(m);
}

int trimmed_degree(const double* p, int n) {
  while (n >= 0 && p[n] == 0.0) --n;
  return n;
}

}  // namespace

std::optional<Margins> polynomial_margins(const ExpandedLoop& e) {
  if (e.num.is_zero() || e.den.is_zero()) return std::nullopt;
  Margins m;
  if (!margins_of_expansion(e.num.ascending().data(), e.num.degree(), e.den.ascending().data(), e.den.degree(),
                            e.log_ratio, e.negative, e.scale, m))
    return std::nullopt;
  return m;
}

SeriesMargins::SeriesMargins(const TransferFunction* compensator, double scale) : scale_(scale) {
  if (!compensator) return;
  const ExpandedLoop c = expand(*compensator, scale);
  num_ = c.num.ascending();
  den_ = c.den.ascending();
  log_ratio_ = c.log_ratio;
  negative_ = c.negative;
}

bool SeriesMargins::operator()(std::span<const double> num, std::span<const double> den, Margins& out) const {
  constexpr std::size_t kMax = 13;
  const int pn = trimmed_degree(num.data(), static_cast<int>(num.size()) - 1);
  const int pd = trimmed_degree(den.data(), static_cast<int>(den.size()) - 1);
  const int cn = static_cast<int>(num_.size()) - 1, cd = static_cast<int>(den_.size()) - 1;
  if (pn < 0 || pd < 0 || (!num_.empty() && (cn < 0 || cd < 0))) return false;
  if (static_cast<std::size_t>(std::max(pn + std::max(cn, 0), pd + std::max(cd, 0))) >= kMax) return false;
  double sn[kMax], sd[kMax];
  double log_ratio = scale_normalized(num.first(static_cast<std::size_t>(pn + 1)), scale_, sn) -
                     scale_normalized(den.first(static_cast<std::size_t>(pd + 1)), scale_, sd);
  if (num_.empty())
    return margins_of_expansion(sn, trimmed_degree(sn, pn), sd, trimmed_degree(sd, pd), log_ratio, false, scale_, out);
  double ln[kMax], ld[kMax];
  log_ratio += log_ratio_ + normalized_product(num_.data(), cn, sn, pn, ln) - normalized_product(den_.data(), cd, sd, pd, ld);
  return margins_of_expansion(ln, trimmed_degree(ln, cn + pn), ld, trimmed_degree(ld, cd + pd), log_ratio, negative_, scale_,
                              out);
}

std::optional<Margins> SeriesMargins::operator()(std::span<const double> num, std::span<const double> den) const {
  Margins m;
  if (!(*this)(num, den, m)) return std::nullopt;
  return m;
}

Margins margins(const Zpk& l, const MarginsOptions& o) {
  Margins m;
  const AxisLoop L(l);
  const bool delayed = l.delay_s > 0.0 && !l.sampled();
  const double floor = delayed ? std::log(1e-6) : -1e300;
  // The polynomial route for a low-degree, delay-free loop: expanded once, for the crossings
  // and the peak alike.
  std::optional<ExpandedLoop> e;
  if (!delayed && l.degree() <= 12 && !l.is_zero()) e = expand(l);
  Crossings c;
  if (!e || !polynomial_crossings(*e, L, &c)) c = certified_crossings(L, floor);
  if (!c.complete) disagree(m, "a crossover could not be resolved (|L| or the phase touches its value at a point of ill "
                               "conditioning)");
  for (const double y : c.gain_y) m.gain_crossings.push_back({l.w_of(y), wrap_deg(180.0 + L.phase(y) * kDegPerRad)});
  // Phase crossovers: at w = 0 (a negative low-frequency gain), inside, and at Nyquist.
  if (L.nu() == 0 && L.bode_gain_negative()) m.phase_crossings.push_back({0.0, -db_of(L.log_bode_gain())});
  for (const double y : c.phase_y) m.phase_crossings.push_back({l.w_of(y), -db_of(L.log_mag(y))});
  if (l.sampled() && L.relative_degree() == 0 && l.negative) m.phase_crossings.push_back({l.w_end(), -db_of(l.log_gain)});
  // Peak sensitivity: 1 / min |1 + L|.
  std::vector<double> seeds = c.gain_y;
  seeds.insert(seeds.end(), c.phase_y.begin(), c.phase_y.end());
  AxisMinimum r;
  if (!e || !polynomial_minimum(*e, L, nullptr, nullptr, seeds, &r)) r = min_return_difference(L);
  if (!r.complete) disagree(m, "the peak sensitivity's search did not converge");
  m.ms_db = r.value > 0.0 ? -20.0 * std::log10(r.value) : Margins::kInf;
  m.w_ms_rad_s = r.at_infinity ? l.w_end() : l.w_of(r.y);
  choose_margins(m);
  // Closed-loop stability: the eigenvalues and the Nyquist count.
  const StabilityVerdict v = closed_loop_stability(l);
  m.closed_loop_stable = v.stable;
  if (!v.verified) disagree(m, v.disagreement);
  if (!m.closed_loop_stable) m.delay_margin_s = 0.0;
  if (o.verify) verify_on_grid(L, l, floor, c.gain_y, c.phase_y, r.value, m);
  return m;
}

AxisMinimum return_difference_minimum(const Zpk& loop, const Zpk* weight) {
  const AxisLoop L(loop);
  std::optional<AxisLoop> W;
  if (weight) W.emplace(*weight);
  const bool delayed = (loop.delay_s > 0.0 && !loop.sampled()) || (weight && weight->delay_s > 0.0 && !weight->sampled());
  const int degree = loop.degree() + (weight ? weight->degree() : 0);
  AxisMinimum r;
  if (!delayed && degree <= 16 && !loop.is_zero() &&
      polynomial_minimum(expand(loop), L, weight, W ? &*W : nullptr, {}, &r))
    return r;
  return min_return_difference(L, W ? &*W : nullptr);
}

Margins margins(const TransferFunction& loop, const MarginsOptions& o) {
  assert(loop.is_proper());
  return margins(zpk(loop), o);
}

Margins sampled_margins(const TransferFunction& compensator, const TransferFunction& plant, double T, double delay,
                        const MarginsOptions& o) {
  return margins(series(tustin(zpk(compensator), T), sampled_plant(zpk(plant), T, delay)), o);
}

}  // namespace loopsmith::lti
