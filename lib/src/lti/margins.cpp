#include "loopsmith/lti/margins.hpp"

#include "loopsmith/units.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>
#include <span>

#include "loopsmith/lti/discretize.hpp"
#include "loopsmith/lti/real_roots.hpp"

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
void split(const Polynomial& p, Vec& e, Vec& o) {
  const int n = p.degree();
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

}  // namespace

RatioMinimum min_ratio_on_axis(const Polynomial& top, const Polynomial& bottom, std::span<const double> y_candidates) {
  Vec et, ot, eb, ob;
  split(top, et, ot);
  split(bottom, eb, ob);
  const Vec a = squared_magnitude(et, ot);
  const Vec b = squared_magnitude(eb, ob);
  const auto at = [](double y) { return std::complex<double>(0.0, y); };
  RatioMinimum best{Margins::kInf, Margins::kNaN, false};
  auto consider = [&](double y) {
    const std::complex<double> d = bottom(at(y));
    if (d == 0.0) return;
    const double v = std::abs(top(at(y)) / d);
    if (v < best.value) best = {v, y, false};
  };
  consider(0.0);
  for (double y : y_candidates) consider(y);
  if (!(best.value < Margins::kInf)) {
    // No usable candidate: a coarse look over eight decades gives a starting bound.
    for (double e = -3.0; e <= 5.0; e += 0.5) consider(std::pow(10.0, e));
  }
  int nmax = std::max(static_cast<int>(a.size()), static_cast<int>(b.size())) * 2 + 2;
  Vec roots_buf(static_cast<std::size_t>(nmax), 0.0);
  std::span<double> roots(&roots_buf[0], roots_buf.size());
  // The global minimum of R = A/B, certified without isolating every stationary point:
  // with mu = the best value seen, the roots of F = A - mu B bound the intervals where
  // R < mu. In each, Descartes' test on the stationarity polynomial P = A'B - AB' says
  // whether it holds a single stationary point (then one bracketed solve finds it, and it
  // is the interval's minimum); otherwise, or if R < mu reaches x = infinity, every
  // stationary point is isolated (the general route).
  Vec st;
  add_product(st, derivative(a), b, 1.0);
  add_product(st, a, derivative(b), -1.0);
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
      double fm = 0.0;
      for (std::size_t k = f.size(); k-- > 0;) fm = fm * mid + f[k];
      if (fm < 0.0) {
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
  int da = 0;
  int db = 0;
  const double la = leading(a, &da);
  const double lb = leading(b, &db);
  const double v_inf = da < db ? 0.0 : (da == db ? std::sqrt(la / lb) : Margins::kInf);
  if (v_inf < best.value) best = {v_inf, Margins::kInf, true};
  return best;
}

namespace {

Margins compute(const Polynomial& N, const Polynomial& D, Axis axis) {
  Margins m;
  Vec en, on, ed, od;
  split(N, en, on);
  split(D, ed, od);

  const Polynomial S = D + N;
  const int n_loop = std::max(N.degree(), D.degree());
  m.closed_loop_stable = S.degree() == n_loop && is_hurwitz(S);

  Vec roots_buf(static_cast<std::size_t>(4 * n_loop + 4), 0.0);
  std::span<double> roots(&roots_buf[0], roots_buf.size());
  auto at = [&](double y) { return std::complex<double>(0.0, y); };

  if (!N.is_zero()) {
    // Gain crossovers.
    Vec g = squared_magnitude(en, on);
    const Vec md = squared_magnitude(ed, od);
    if (g.size() < md.size()) g.resize(md.size(), 0.0);
    for (std::size_t k = 0; k < md.size(); ++k) g[k] -= md[k];
    int nr = positive_real_roots(g.span(), roots);
    for (int i = 0; i < nr; ++i) {
      const double y = std::sqrt(roots[static_cast<std::size_t>(i)]);
      const std::complex<double> d = D(at(y));
      if (d == 0.0) continue;
      const std::complex<double> l = N(at(y)) / d;
      m.gain_crossings.push_back({axis.to_w(y), wrap_deg(180.0 + std::arg(l) * kDegPerRad)});
    }

    // Phase crossovers: at y = 0, inside, and at y = infinity.
    auto add_phase = [&](double w, std::complex<double> l) {
      if (!(l.real() < 0.0) || l == 0.0) return;
      m.phase_crossings.push_back({w, -20.0 * std::log10(std::abs(l))});
    };
    if (D[0] != 0.0 && N[0] != 0.0) add_phase(0.0, N[0] / D[0]);
    Vec h;
    add_product(h, on, ed, 1.0);
    add_product(h, en, od, -1.0);
    nr = positive_real_roots(h.span(), roots);
    for (int i = 0; i < nr; ++i) {
      const double y = std::sqrt(roots[static_cast<std::size_t>(i)]);
      const std::complex<double> d = D(at(y));
      const std::complex<double> nn = N(at(y));
      if (d == 0.0 || nn == 0.0) continue;
      add_phase(axis.to_w(y), nn / d);
    }
    if (axis.w_plane && N.degree() == D.degree()) add_phase(axis.w_at_infinity(), N.leading() / D.leading());
  }

  // Peak sensitivity: the minimum of |1 + L| = |S| / |D| over y in [0, inf], started from
  // its values at the crossings (where it usually is).
  {
    std::vector<double> ys;
    auto y_of = [&](double w) { return axis.w_plane ? std::tan(0.5 * w * axis.T) : w; };
    for (const auto& c : m.gain_crossings) ys.push_back(y_of(c.w_rad_s));
    for (const auto& c : m.phase_crossings)
      if (std::isfinite(c.w_rad_s) && c.w_rad_s < axis.w_at_infinity()) ys.push_back(y_of(c.w_rad_s));
    const RatioMinimum r = min_ratio_on_axis(S, D, ys);
    m.ms_db = r.value > 0.0 ? -20.0 * std::log10(r.value) : Margins::kInf;
    m.w_ms_rad_s = r.at_infinity ? axis.w_at_infinity() : axis.to_w(r.y);
  }

  // The margins chosen among the crossings.
  for (const auto& c : m.phase_crossings) {
    if (std::isnan(m.w_phase_crossover_rad_s) || std::abs(c.gain_margin_db) < std::abs(m.gain_margin_db)) {
      m.gain_margin_db = c.gain_margin_db;
      m.w_phase_crossover_rad_s = c.w_rad_s;
    }
  }
  for (const auto& c : m.gain_crossings) {
    if (std::isnan(m.w_gain_crossover_rad_s) ||
        std::abs(c.phase_margin_deg) < std::abs(m.phase_margin_deg)) {
      m.phase_margin_deg = c.phase_margin_deg;
      m.w_gain_crossover_rad_s = c.w_rad_s;
    }
    if (c.w_rad_s > 0.0) {
      double lag = std::fmod(c.phase_margin_deg, 360.0);
      if (lag < 0.0) lag += 360.0;
      m.delay_margin_s = std::min(m.delay_margin_s, lag / kDegPerRad / c.w_rad_s);
    }
  }
  if (!m.closed_loop_stable) m.delay_margin_s = 0.0;
  return m;
}

}  // namespace

bool is_hurwitz(const Polynomial& p) {
  const int n = p.degree();
  if (n < 0) return false;
  if (n == 0) return true;
  const double sgn = p.leading() > 0.0 ? 1.0 : -1.0;
  for (int k = 0; k <= n; ++k)
    if (!(sgn * p[k] > 0.0)) return false;  // necessary condition, also rejects NaN
  if (n <= 2) return true;

  // Routh array, two rows at a time (descending powers).
  const std::size_t w = static_cast<std::size_t>(n / 2 + 1);
  Vec r0(w, 0.0), r1(w, 0.0), r2(w, 0.0);
  for (int k = 0; k <= n; ++k) {
    const std::size_t col = static_cast<std::size_t>(k / 2);
    (k % 2 == 0 ? r0 : r1)[col] = sgn * p[n - k];
  }
  bool uncertain = false;
  for (int row = 2; row <= n; ++row) {
    double rmax = 0.0;
    for (double x : r1) rmax = std::max(rmax, std::abs(x));
    if (!(r1[0] > 0.0)) return false;
    if (r1[0] < 1e-9 * rmax) uncertain = true;
    for (std::size_t j = 0; j + 1 < w; ++j) r2[j] = r0[j + 1] - r0[0] * r1[j + 1] / r1[0];
    r2[w - 1] = 0.0;
    std::swap(r0, r1);
    std::swap(r1, r2);
  }
  if (!(r1[0] > 0.0)) return false;
  if (!uncertain) return true;
  for (const auto& r : p.roots())
    if (!(r.real() < 0.0)) return false;
  return true;
}

Margins margins(const TransferFunction& loop) {
  assert(loop.is_proper());
  return compute(loop.num(), loop.den(), Axis{});
}

Margins margins(const WPlaneTransferFunction& loop) {
  return compute(loop.num(), loop.den(), Axis{true, loop.sample_time()});
}

Margins sampled_margins(const TransferFunction& compensator, const TransferFunction& plant, double T) {
  return margins(series(tustin_w_plane(compensator, T), zoh_w_plane(plant, T)));
}

}  // namespace loopsmith::lti
