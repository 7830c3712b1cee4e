#include "loopsmith/lti/real_roots.hpp"

#include <algorithm>
#include <bit>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <limits>

namespace loopsmith::lti {
namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();

// log2|v| from below, read off the bits of a finite nonzero v: its exponent plus t = the
// mantissa's fraction, since t <= log2(1 + t) <= t + 0.0861 on [0, 1). (frexp and log are
// library calls; the root bounds below need a few of these a polynomial.)
double log2_low(double v) noexcept {
  const auto bits = std::bit_cast<std::uint64_t>(v);
  const auto field = static_cast<int>((bits >> 52) & 0x7ff);
  if (field == 0 || field == 0x7ff) return std::log2(std::abs(v));  // subnormal (or not finite)
  const double t = std::bit_cast<double>((bits & 0x000fffffffffffffULL) | 0x3ff0000000000000ULL) - 1.0;
  return static_cast<double>(field - 1023) + t;
}
constexpr double kLog2Slack = 0.0861;

// 2^k for an integer k in the normal range, exactly.
double pow2(int k) noexcept { return std::bit_cast<double>(static_cast<std::uint64_t>(k + 1023) << 52); }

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
  // First guess: the root of the second-order Taylor model at the end where |f| is smaller
  // (that end is often a critical point of the caller's, where f' = 0 and a linear guess fails).
  if (std::isnan(x)) {
    const double e = std::abs(flo) < std::abs(fhi) ? lo : hi;
    double f = b[n], d1 = 0.0, d2 = 0.0;
    for (int k = n - 1; k >= 0; --k) {
      d2 = d2 * e + d1;
      d1 = d1 * e + f;
      f = f * e + b[k];
    }
    // f + d1 t + d2 t^2 = 0 (d2 is f''/2), t toward the bracket's inside.
    const double disc = d1 * d1 - 4.0 * d2 * f;
    if (disc >= 0.0 && d2 != 0.0) {
      const double q = -0.5 * (d1 + std::copysign(std::sqrt(disc), d1));
      const double t1 = q / d2, t2 = q != 0.0 ? f / q : t1;
      const bool up = e == lo;
      double t = std::numeric_limits<double>::quiet_NaN();
      for (const double c : {t1, t2})
        if ((up ? c > 0.0 : c < 0.0) && (std::isnan(t) || std::abs(c) < std::abs(t))) t = c;
      x = e + t;
    }
  }
  // Else, while the bracket spans more than a factor 4, bisect it geometrically: roots sit
  // anywhere over many decades, and Newton from far below a root of a degree-n polynomial creeps
  // at 1/n of the distance a step. (An interval starting at 0 is treated as starting 30 decades
  // below its end: the polynomial is balanced, its roots are not that small.)
  // The bracket's middle: geometric while it spans more than a factor 4, else arithmetic.
  const auto middle = [&] {
    const double g = lo > 0.0 ? lo : hi * 1e-30;
    return hi > 4.0 * g ? std::sqrt(g * hi) : 0.5 * (lo + hi);
  };
  double glo = lo > 0.0 ? lo : hi * 1e-30;
  while (!(x > lo && x < hi) && hi > 4.0 * glo) {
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
  if (!(x > lo && x < hi)) x = lo - flo * (hi - lo) / (fhi - flo);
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
      const double mid = middle();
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

// A coefficient and its magnitude bound, transformed together (one vector operation for both).
typedef double Pair __attribute__((vector_size(16)));

// q(t) <- q(t + c) on the coefficients, and the same with |c| on the magnitudes (which then
// bound every partial sum a coefficient went through).
void taylor_shift(Pair* q, int n, double c) noexcept {
  const Pair by = {c, std::abs(c)};
  for (int i = 0; i < n; ++i)
    for (int k = n - 1; k >= i; --k) q[k] += by * q[k + 1];
}

// The coefficients whose positive roots are p's roots in (lo, hi): p(lo + t) for hi = inf, else
// (1 + t)^n p((lo + hi t) / (1 + t)) (the Vincent-Collins-Akritas transform).
void to_interval(Pair* q, int n, double lo, double hi) noexcept {
  if (lo != 0.0) taylor_shift(q, n, lo);  // p(lo + t)
  if (std::isfinite(hi)) {
    // p(lo + (hi - lo) u), reversed (u -> 1/u) and shifted by 1.
    const double w = hi - lo;
    double f = 1.0;
    for (int k = 0; k <= n; ++k) {
      q[k] *= f;
      f *= w;
    }
    std::reverse(q, q + n + 1);
    taylor_shift(q, n, 1.0);
  }
}

// A transformed coefficient's rounding bound relative to its magnitude: each took at most 2n + 2
// roundings on its way, each within eps of a partial sum bounded by the magnitude.
double rounding_tol(int n) noexcept { return 4.0 * static_cast<double>(2 * n + 4) * kEps; }

int descartes_count(const Pair* q, int n) noexcept {
  const double tol = rounding_tol(n);
  int changes = 0;
  bool last_negative = false, any = false;
  for (int k = 0; k <= n; ++k) {
    const double v = q[k][0], r = q[k][1];
    if (r == 0.0) continue;  // an exact zero
    if (!(std::abs(v) > tol * r)) return -1;  // no certain sign
    const bool negative = v < 0.0;
    changes += any && negative != last_negative;
    last_negative = negative;
    any = true;
  }
  return changes;
}

// Whether sum q_k t^k keeps one sign for t > 0, certified: its end coefficients have one certain
// sign and every coefficient of the other sign (or of no certain sign) is covered by its nearest
// coefficients of the ends' sign, by the weighted AM-GM inequality
//   a t^i + b t^j >= (a / w1)^w1 (b / w2)^w2 t^k,  w1 = (j - k) / (j - i), w2 = (k - i) / (j - i),
// each such coefficient given an equal share of the neighbours on either side (a neighbour
// shared by the runs on its two sides gives each half), all on the coefficients' bounds.
bool one_sign(const Pair* q, int n) noexcept {
  const double tol = rounding_tol(n);
  const double s = q[0][0] < 0.0 ? -1.0 : 1.0;
  auto low = [&](int k) { return s * q[k][0] - tol * q[k][1]; };  // a lower bound on s q_k
  if (!(low(0) > 0.0) || !(low(n) > 0.0)) return false;
  bool good[48];
  int runs_at[48];  // runs of bad coefficients a good one borders (0, 1 or 2)
  for (int k = 0; k <= n; ++k) good[k] = low(k) > 0.0, runs_at[k] = 0;
  for (int k = 1; k <= n; ++k)
    if (good[k] != good[k - 1]) ++runs_at[good[k] ? k : k - 1];
  int i = 0;
  while (i < n) {
    int j = i + 1;
    while (!good[j]) ++j;
    const int m = j - i - 1;  // the bad coefficients between good i and j
    if (m == 1 && j - i == 2) {
      // The common case, a single coefficient between two: a t^i + b t^(i+2) >= 2 sqrt(ab) t^(i+1).
      const double c = std::abs(q[i + 1][0]) + tol * q[i + 1][1];
      if (!(c * c < 4.0 * (low(i) / runs_at[i]) * (low(j) / runs_at[j]) * (1.0 - 1e-12))) return false;
    } else if (m > 0) {
      const double la = std::log2(low(i) / (runs_at[i] * m)), lb = std::log2(low(j) / (runs_at[j] * m));
      for (int k = i + 1; k < j; ++k) {
        const double w1 = static_cast<double>(j - k) / (j - i), w2 = 1.0 - w1;
        const double need = std::log2(std::abs(q[k][0]) + tol * q[k][1]);
        if (!(need < w1 * (la - std::log2(w1)) + w2 * (lb - std::log2(w2)) - 1e-9)) return false;
      }
    }
    i = j;
  }
  return true;
}

// p's coefficients p[0..n] beside their magnitudes (|coefficient|, or the caller's where a
// coefficient came out of a cancellation), which bound their rounding, into q.
void load(std::span<const double> a, int n, std::span<const double> magnitude, Pair* q) noexcept {
  for (int k = 0; k <= n; ++k) {
    const auto K = static_cast<std::size_t>(k);
    const double m = K < magnitude.size() ? std::max(std::abs(a[K]), magnitude[K]) : std::abs(a[K]);
    q[k] = Pair{a[K], m};
  }
}

int degree_of(std::span<const double> a) noexcept {
  int n = static_cast<int>(a.size()) - 1;
  while (n >= 0 && a[static_cast<std::size_t>(n)] == 0.0) --n;
  return n;
}

}  // namespace

double positive_root_bound(std::span<const double> a) {
  int n = static_cast<int>(a.size()) - 1;
  while (n >= 0 && a[static_cast<std::size_t>(n)] == 0.0) --n;
  if (n <= 0) return 0.0;
  const double lead = a[static_cast<std::size_t>(n)];
  // 2 max_k |a_k / a_n|^(1/(n-k)) over the a_k of the other sign than a_n, the logs bounded
  // from the bits (log2_low): no log a coefficient, one exp2, a bound at most 6 % above
  // Kioustelidis'.
  double log2_bound = -std::numeric_limits<double>::infinity();
  const double log2_lead = log2_low(lead);
  for (int k = 0; k < n; ++k) {
    const double c = a[static_cast<std::size_t>(k)];
    if (c != 0.0 && (c < 0.0) != (lead < 0.0))
      log2_bound = std::max(log2_bound, (log2_low(c) + kLog2Slack - log2_lead) / (n - k));
  }
  return std::isinf(log2_bound) ? 0.0 : 2.0 * std::exp2(log2_bound);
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

  // Balance: x = sigma y with sigma the power of two nearest the geometric mean of the root
  // moduli (a power of two: the scaled coefficients carry no rounding).
  const double sigma = pow2(std::clamp(static_cast<int>(std::lround((log2_low(a[0]) - log2_low(a[n])) / n)), -1000, 1000));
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
  const double norm = std::copysign(pow2(std::clamp(-static_cast<int>(std::floor(log2_low(bmax))), -1000, 1000)),
                                     b[n]);  // exact, as sigma
  for (int k = 0; k <= n; ++k) b[k] *= norm;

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


int certified_root_bound(std::span<const double> a, double lo, double hi, std::span<const double> magnitude) {
  const int n = degree_of(a);
  if (n <= 0 || n >= 48) return -1;
  Pair q[48];
  load(a, n, magnitude, q);
  to_interval(q, n, lo, hi);
  const int c = descartes_count(q, n);
  return c > 0 && c % 2 == 0 && one_sign(q, n) ? 0 : c;
}

int descartes_bound(std::span<const double> a, double lo, double hi, std::span<const double> magnitude) {
  const int n = degree_of(a);
  if (n <= 0) return 0;
  Pair small[48];
  std::vector<Pair> large;
  Pair* q = small;
  if (n >= 48) {
    large.resize(static_cast<std::size_t>(n + 1));
    q = large.data();
  }
  load(a, n, magnitude, q);
  to_interval(q, n, lo, hi);
  return descartes_count(q, n);
}

double bracketed_root(std::span<const double> a, double lo, double hi, double rel_tol) {
  int n = static_cast<int>(a.size()) - 1;
  while (n >= 0 && a[static_cast<std::size_t>(n)] == 0.0) --n;
  assert(n >= 1);
  return bracketed_root(a.data(), n, lo, hi, horner(a.data(), n, lo), horner(a.data(), n, hi), std::max(rel_tol, 2.0 * kEps));
}

std::vector<double> positive_real_roots(const Polynomial& p) {
  std::vector<double> out(static_cast<std::size_t>(std::max(p.degree(), 0)));
  const int n = positive_real_roots(p.ascending(), out);
  out.resize(static_cast<std::size_t>(n));
  return out;
}

}  // namespace loopsmith::lti
