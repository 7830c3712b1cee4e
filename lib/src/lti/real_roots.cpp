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
double bracketed_root(const double* b, int n, double lo, double hi, double flo) noexcept {
  double x = 0.5 * (lo + hi);
  double dx_old = hi - lo;
  double dx = dx_old;
  for (int it = 0; it < 200; ++it) {
    // f and f' together by Horner.
    double f = b[n];
    double df = 0.0;
    for (int k = n - 1; k >= 0; --k) {
      df = df * x + f;
      f = f * x + b[k];
    }
    if (f == 0.0) return x;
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
      dx = 0.5 * (hi - lo);
      x = lo + dx;
    }
    if (std::abs(dx) <= 2.0 * kEps * std::abs(x) || hi - lo <= 2.0 * kEps * std::abs(x)) return x;
  }
  return x;
}

// Roots of b (degree n, b[n] != 0) in the open interval (lo, hi); work has room for the
// derivatives of every level (n (n + 1) / 2 doubles) and roots for the critical points.
int isolate(const double* b, int n, double lo, double hi, double* out, double* work) noexcept {
  if (n <= 0) return 0;
  if (n == 1) {
    const double r = -b[0] / b[1];
    if (r > lo && r < hi) {
      out[0] = r;
      return 1;
    }
    return 0;
  }
  // Critical points: roots of the derivative in (lo, hi).
  double* d = work;
  for (int k = 1; k <= n; ++k) d[k - 1] = static_cast<double>(k) * b[k];
  double* crit = work + n;
  const int nc = isolate(d, n - 1, lo, hi, crit, work + 2 * n);

  int count = 0;
  double a = lo;
  double fa = value_at(b, n, a);
  for (int i = 0; i <= nc; ++i) {
    const double c = i < nc ? crit[i] : hi;
    double fc = value_at(b, n, c);
    if (i < nc && std::abs(fc) <= 16.0 * kEps * horner_abs(b, n, c)) fc = 0.0;  // tangency
    if (fa != 0.0 && fc != 0.0 && ((fa < 0.0) != (fc < 0.0))) {
      out[count++] = bracketed_root(b, n, a, c, fa);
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

int positive_real_roots(std::span<const double> ascending, std::span<double> out) {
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

  // Descartes' rule of signs, and the Kioustelidis bound on the positive roots.
  int changes = 0;
  double last = b[0];
  double bound = 0.0;
  for (int k = 1; k <= n; ++k) {
    if (b[k] != 0.0) {
      if ((b[k] < 0.0) != (last < 0.0)) ++changes;
      last = b[k];
    }
  }
  for (int k = 0; k < n; ++k)
    if (b[k] < 0.0) bound = std::max(bound, std::pow(-b[k] / b[n], 1.0 / (n - k)));
  if (changes == 0) return 0;
  const double hi = 2.0 * bound * (1.0 + 1e-12) + std::numeric_limits<double>::min();

  double* roots = b + (n + 1);
  double* work = roots + (n + 1);
  int count = 0;
  if (changes == 1) {
    const double f0 = b[0];  // nonzero: the roots at 0 were removed
    roots[0] = bracketed_root(b, n, 0.0, hi, f0);
    count = 1;
  } else {
    count = isolate(b, n, 0.0, hi, roots, work);
  }
  assert(count <= static_cast<int>(out.size()));
  for (int i = 0; i < count; ++i) out[static_cast<std::size_t>(i)] = roots[i] * sigma;
  std::sort(out.begin(), out.begin() + count);
  return count;
}

std::vector<double> positive_real_roots(const Polynomial& p) {
  std::vector<double> out(static_cast<std::size_t>(std::max(p.degree(), 0)));
  const int n = positive_real_roots(p.ascending(), out);
  out.resize(static_cast<std::size_t>(n));
  return out;
}

}  // namespace loopsmith::lti
