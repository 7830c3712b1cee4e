#include "loopsmith/lti/real_roots.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

namespace loopsmith::lti {
namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();

double horner(const double* b, int n, double x) noexcept {
  double v = b[n];
  for (int k = n - 1; k >= 0; --k) v = v * x + b[k];
  return v;
}

// Value and a bound on its rounding error (the running error bound of Higham, 5.1, simplified
// to the sum of |b_k| x^k).
double horner_abs(const double* b, int n, double x) noexcept {
  double v = std::abs(b[n]);
  for (int k = n - 1; k >= 0; --k) v = v * x + std::abs(b[k]);
  return v;
}

// Sign of the polynomial just right of x = lo = 0 when b[0] == 0: that of the lowest nonzero
// coefficient.
double value_at(const double* b, int n, double x) noexcept {
  if (x == 0.0) {
    for (int k = 0; k <= n; ++k)
      if (b[k] != 0.0) return k == 0 ? b[0] : std::copysign(std::numeric_limits<double>::min(), b[k]);
    return 0.0;
  }
  return horner(b, n, x);
}

// The single root of a monotonic polynomial in (lo, hi) with f(lo) f(hi) < 0: Newton steps,
// falling back to bisection whenever a step leaves the bracket or does not shrink it enough.
// rel_tol: relative accuracy wanted in x (2 eps for roots; critical points need far less:
// f is flat there, so an error d in c changes f(c) only by f'' d^2 / 2).
double bracketed_root(const double* b, int n, double lo, double hi, double flo, double fhi, double rel_tol) noexcept {
  // While the bracket spans more than a factor 4, bisect it geometrically: roots sit anywhere
  // over many decades, and Newton from far below a root of a degree-n polynomial creeps at
  // 1/n of the distance a step. (An interval starting at 0 is treated as starting 30 decades
  // below its end: the polynomial is balanced, its roots are not that small.)
  // A quadratic (the critical points of a cubic, a common level of the recursion): its roots in
  // closed form (the cancellation-free pair), the one in the bracket polished below.
  double x = std::numeric_limits<double>::quiet_NaN();
  if (n == 2 && b[2] != 0.0) {
    const double disc = b[1] * b[1] - 4.0 * b[2] * b[0];
    if (disc >= 0.0) {
      const double q = -0.5 * (b[1] + std::copysign(std::sqrt(disc), b[1]));
      for (const double r : {q / b[2], q != 0.0 ? b[0] / q : x})
        if (r > lo && r < hi) x = r;
    }
  }
  double glo = lo > 0.0 ? lo : hi * 1e-30;
  while (std::isnan(x) && hi > 4.0 * glo) {
    const double mid = std::sqrt(glo * hi);
    const double f = horner(b, n, mid);
    if (f == 0.0) return mid;
    if ((f < 0.0) == (flo < 0.0)) {
      glo = lo = mid;
      flo = f;
    } else {
      hi = mid;
      fhi = f;
    }
  }
  // First guess by linear interpolation between the bracket's ends (clamped inside it).
  if (std::isnan(x)) x = lo - flo * (hi - lo) / (fhi - flo);
  if (!(x > lo && x < hi)) x = 0.5 * (lo + hi);
  double dx_old = hi - lo;
  double dx = dx_old;
  for (int it = 0; it < 200; ++it) {
    // f, f' and the rounding-error bound of f, together by Horner.
    double f = b[n];
    double df = 0.0;
    double fabs_bound = std::abs(b[n]);
    const double ax = std::abs(x);
    for (int k = n - 1; k >= 0; --k) {
      df = df * x + f;
      f = f * x + b[k];
      fabs_bound = fabs_bound * ax + std::abs(b[k]);
    }
    // f is at the level of its own rounding error: x is a root to working precision.
    if (std::abs(f) <= 4.0 * kEps * fabs_bound) return x;
    if ((f < 0.0) == (flo < 0.0)) {
      lo = x;
    } else {
      hi = x;
    }
    const double newton = x - f / df;
    if (df != 0.0 && newton > lo && newton < hi && std::abs(2.0 * (x - newton)) < std::abs(dx_old)) {
      dx_old = dx;
      dx = x - newton;
      x = newton;
    } else {
      dx_old = dx;
      const double mid = 0.5 * (lo + hi);
      dx = x - mid;
      x = mid;
    }
    if (std::abs(dx) <= rel_tol * std::abs(x) || hi - lo <= rel_tol * std::abs(x)) return x;
  }
  return x;
}

int sign_changes(const double* b, int n) noexcept {
  int changes = 0;
  double last = 0.0;
  for (int k = 0; k <= n; ++k) {
    if (b[k] == 0.0) continue;
    if (last != 0.0 && (b[k] < 0.0) != (last < 0.0)) ++changes;
    last = b[k];
  }
  return changes;
}

// Roots of b (degree n, b[n] != 0) in the open interval (0, hi); work has room for the
// derivatives of every level and their critical points. rel_tol as for bracketed_root.
int isolate(const double* b, int n, double hi, double* out, double* work, double rel_tol) noexcept {
  constexpr double lo = 0.0;
  if (n <= 0) return 0;
  // Descartes: the number of positive roots is at most the number of sign changes.
  const int changes = sign_changes(b, n);
  if (changes == 0) return 0;
  if (n == 1 || changes == 1) {
    const double fa = value_at(b, n, lo);
    const double fb = value_at(b, n, hi);
    if (fa != 0.0 && fb != 0.0 && (fa < 0.0) != (fb < 0.0)) {
      out[0] = n == 1 ? -b[0] / b[1] : bracketed_root(b, n, lo, hi, fa, fb, rel_tol);
      return out[0] > lo && out[0] < hi ? 1 : 0;
    }
    return 0;
  }
  // Critical points: roots of the derivative in (lo, hi), only as accurate as isolation needs.
  double* d = work;
  for (int k = 1; k <= n; ++k) d[k - 1] = static_cast<double>(k) * b[k];
  double* crit = work + n;
  const int nc = isolate(d, n - 1, hi, crit, work + 2 * n, 1e-7);

  int count = 0;
  double a = lo;
  double fa = value_at(b, n, a);
  for (int i = 0; i <= nc; ++i) {
    const double c = i < nc ? crit[i] : hi;
    double fc = value_at(b, n, c);
    if (i < nc && std::abs(fc) <= 16.0 * kEps * horner_abs(b, n, c)) fc = 0.0;  // tangency
    if (fa != 0.0 && fc != 0.0 && ((fa < 0.0) != (fc < 0.0))) {
      out[count++] = bracketed_root(b, n, a, c, fa, fc, rel_tol);
    } else if (fc == 0.0 && i < nc) {
      out[count++] = c;
    }
    // After a tangency fa is 0: the polynomial is monotonic on the next interval and already
    // zero at its left end, so no further root lies inside it.
    a = c;
    fa = fc;
  }
  return count;
}

}  // namespace

double positive_root_bound(std::span<const double> a) {
  int n = static_cast<int>(a.size()) - 1;
  while (n >= 0 && a[static_cast<std::size_t>(n)] == 0.0) --n;
  if (n <= 0) return 0.0;
  const double lead = a[static_cast<std::size_t>(n)];
  // max_k (-c_k)^(1/(n-k)) by logarithms: one exp instead of a pow per coefficient.
  double log_bound = -std::numeric_limits<double>::infinity();
  for (int k = 0; k < n; ++k) {
    const double c = a[static_cast<std::size_t>(k)] / lead;
    if (c < 0.0) log_bound = std::max(log_bound, std::log(-c) / (n - k));
  }
  return std::isinf(log_bound) ? 0.0 : 2.0 * std::exp(log_bound);
}

int positive_real_roots(std::span<const double> ascending, std::span<double> out) {
  return positive_real_roots(ascending, out, std::numeric_limits<double>::infinity());
}

int positive_real_roots(std::span<const double> ascending, std::span<double> out, double x_max) {
  int n = static_cast<int>(ascending.size()) - 1;
  while (n >= 0 && ascending[static_cast<std::size_t>(n)] == 0.0) --n;
  int k0 = 0;
  while (k0 <= n && ascending[static_cast<std::size_t>(k0)] == 0.0) ++k0;
  if (n - k0 <= 0) return 0;
  const double* a = ascending.data() + k0;
  n -= k0;
  for (int k = 0; k <= n; ++k)
    if (!std::isfinite(a[k])) return 0;

  // Balance: x = sigma y with sigma the geometric mean of the root moduli.
  const double sigma = std::pow(std::abs(a[0]) / std::abs(a[n]), 1.0 / n);
  double stack[48 * 49];
  std::vector<double> heap;
  // b, the roots, and per recursion level a derivative and its critical points.
  const std::size_t need = static_cast<std::size_t>((n + 1) * (n + 2) + 8);
  double* b = stack;
  if (need > std::size(stack)) {
    heap.resize(need);
    b = heap.data();
  }
  double scale = 1.0;
  double bmax = 0.0;
  for (int k = 0; k <= n; ++k) {
    b[k] = a[k] * scale;
    scale *= sigma;
    bmax = std::max(bmax, std::abs(b[k]));
  }
  const double sgn = b[n] > 0.0 ? 1.0 : -1.0;
  for (int k = 0; k <= n; ++k) b[k] *= sgn / bmax;

  // The Kioustelidis bound on the positive roots.
  const double bound = positive_root_bound({b, static_cast<std::size_t>(n + 1)});
  if (bound == 0.0) return 0;  // no negative coefficient: no sign change, no positive root
  const double hi = std::min(bound * (1.0 + 1e-12) + std::numeric_limits<double>::min(), x_max / sigma);
  if (!(hi > 0.0)) return 0;

  double* roots = b + (n + 1);
  double* work = roots + (n + 1);
  const int count = isolate(b, n, hi, roots, work, 2.0 * kEps);
  assert(count <= static_cast<int>(out.size()));
  for (int i = 0; i < count; ++i) out[static_cast<std::size_t>(i)] = roots[i] * sigma;
  std::sort(out.begin(), out.begin() + count);
  return count;
}

int descartes_bound(std::span<const double> a, double lo, double hi) {
  int n = static_cast<int>(a.size()) - 1;
  while (n >= 0 && a[static_cast<std::size_t>(n)] == 0.0) --n;
  if (n <= 0) return 0;
  std::vector<double> q(a.begin(), a.begin() + n + 1);
  // q(u) = p(lo + (hi - lo) u): Taylor shift by lo, then scale.
  for (int i = 0; i < n; ++i)
    for (int k = n - 1; k >= i; --k) q[static_cast<std::size_t>(k)] += lo * q[static_cast<std::size_t>(k + 1)];
  double f = 1.0;
  for (double& c : q) {
    c *= f;
    f *= hi - lo;
  }
  // Reverse (u -> 1/u) and shift by 1: the roots of p in (lo, hi) are the positive roots.
  std::reverse(q.begin(), q.end());
  for (int i = 0; i < n; ++i)
    for (int k = n - 1; k >= i; --k) q[static_cast<std::size_t>(k)] += q[static_cast<std::size_t>(k + 1)];
  return sign_changes(q.data(), n);
}

double bracketed_root(std::span<const double> a, double lo, double hi) {
  int n = static_cast<int>(a.size()) - 1;
  while (n >= 0 && a[static_cast<std::size_t>(n)] == 0.0) --n;
  assert(n >= 1);
  return bracketed_root(a.data(), n, lo, hi, horner(a.data(), n, lo), horner(a.data(), n, hi), 2.0 * kEps);
}

std::vector<double> positive_real_roots(const Polynomial& p) {
  std::vector<double> out(static_cast<std::size_t>(std::max(p.degree(), 0)));
  const int n = positive_real_roots(p.ascending(), out);
  out.resize(static_cast<std::size_t>(n));
  return out;
}

}  // namespace loopsmith::lti
