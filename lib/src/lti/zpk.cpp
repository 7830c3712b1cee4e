#include "loopsmith/lti/zpk.hpp"

#include <algorithm>
#include <bit>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>

namespace loopsmith::lti {
namespace {

using C = std::complex<double>;
constexpr double kInf = std::numeric_limits<double>::infinity();

// A root within kAxisTolerance of the imaginary axis is put on it: its real part is the rounding
// of an exact zero (an integrator, an undamped mode), and its sign must not decide stability.
C snapped(C r) {
  if (std::abs(r.real()) <= kAxisTolerance * std::abs(r)) r.real(0.0);
  if (std::abs(r.imag()) <= kAxisTolerance * std::abs(r)) r.imag(0.0);
  return r;
}

// The angle of 1 - jy/c, c = a + jb: atan2(-y a, |c|^2 - y b), continuous in y for a != 0 and 0
// at y = 0; a root on the axis (a = 0) is taken as the limit from the left half plane, its angle
// jumping from 0 to pi as y passes b.
double angle(double a, double b, double abs2, double y) {
  return std::atan2(a == 0.0 ? 0.0 : -y * a, abs2 - y * b);
}

std::vector<C> snapped(std::vector<C> v) {
  for (auto& r : v) r = snapped(r);
  return v;
}

// Pads an enclosure computed in floating point so that rounding never excludes a value the exact
// function takes (a poor man's outward rounding).
std::pair<double, double> padded(double lo, double hi, double terms) {
  const double e = 1e-13 * (std::abs(lo) + std::abs(hi)) + terms * 1e-15;
  return {lo - e, hi + e};
}

}  // namespace

double Zpk::y_of(double w) const noexcept {
  return sampled() ? 2.0 / sample_time_s * std::tan(0.5 * w * sample_time_s) : w;
}

double Zpk::w_of(double y) const noexcept {
  return sampled() ? 2.0 / sample_time_s * std::atan(0.5 * y * sample_time_s) : y;
}

double Zpk::w_end() const noexcept { return sampled() ? std::numbers::pi / sample_time_s : kInf; }

C Zpk::operator()(C lambda) const noexcept {
  if (is_zero()) return 0.0;
  C lg(log_gain, negative ? std::numbers::pi : 0.0);
  for (const C& z : zeros) lg += std::log(lambda - z);
  for (const C& p : poles) lg -= std::log(lambda - p);
  lg -= lambda * delay_s;
  return std::exp(lg);
}

Zpk zpk(const TransferFunction& g) {
  Zpk l;
  if (g.num().is_zero()) {
    l.log_gain = -kInf;
    return l;
  }
  l.zeros = snapped(g.num().roots());
  l.poles = snapped(g.den().roots());
  l.log_gain = std::log(std::abs(g.num().leading())) - std::log(std::abs(g.den().leading()));
  l.negative = (g.num().leading() < 0.0) != (g.den().leading() < 0.0);
  return l;
}

Zpk zpk_gain(double k, double T) {
  Zpk l;
  l.log_gain = k == 0.0 ? -kInf : std::log(std::abs(k));
  l.negative = k < 0.0;
  l.sample_time_s = T;
  return l;
}

Zpk series(const Zpk& a, const Zpk& b) {
  assert(a.sample_time_s == b.sample_time_s);
  Zpk l = a;
  l.zeros.insert(l.zeros.end(), b.zeros.begin(), b.zeros.end());
  l.poles.insert(l.poles.end(), b.poles.begin(), b.poles.end());
  l.log_gain = a.log_gain + b.log_gain;
  l.negative = a.negative != b.negative;
  l.delay_s = a.delay_s + b.delay_s;
  return l;
}

Zpk tustin(const Zpk& c, double T, double wp) {
  assert(!c.sampled() && T > 0.0);
  Zpk l = c;
  l.sample_time_s = T;
  l.delay_s = 0.0;
  if (wp > 0.0) {
    const double cc = wp / std::tan(0.5 * wp * T);
    const double q = 2.0 / (cc * T);
    for (auto& z : l.zeros) z *= q;
    for (auto& p : l.poles) p *= q;
    l.log_gain += (static_cast<double>(l.poles.size()) - static_cast<double>(l.zeros.size())) * std::log(q);
  }
  return l;
}

ExpandedLoop expand(const Zpk& l) {
  double sum = 0.0;
  int n = 0;
  for (const auto* roots : {&l.zeros, &l.poles})
    for (const C& r : *roots)
      if (r != 0.0) sum += std::log(std::abs(r)), ++n;
  return expand(l, n > 0 ? std::exp(sum / n) : 1.0);
}

ExpandedLoop expand(const Zpk& l, double scale) {
  ExpandedLoop e;
  e.scale = scale;
  std::vector<C> z, p;
  for (const C& r : l.zeros) z.push_back(r / e.scale);
  for (const C& r : l.poles) p.push_back(r / e.scale);
  e.num = Polynomial::from_roots(z);
  e.den = Polynomial::from_roots(p);
  e.log_ratio = l.log_gain + (static_cast<double>(l.zeros.size()) - static_cast<double>(l.poles.size())) * std::log(e.scale);
  e.negative = l.negative;
  return e;
}

namespace {
// Each term p_k scale^k is carried as a mantissa and a power of two, so no term over- or
// underflows whatever the coefficients' range (1e+-200 scaled by 1e+-3 a power), with one
// rounding a multiplication and a single log (the Monte Carlo expands a plant a sample).
}  // namespace

double scale_normalized(std::span<const double> a, double scale, std::span<double> c) {
  assert(c.size() >= a.size());
  const std::size_t n = a.size();
  std::fill(c.begin(), c.begin() + static_cast<std::ptrdiff_t>(n), 0.0);
  // The common case, every term and power of scale well inside the range of a double: the
  // terms directly.
  {
    // (binary exponents, within 1 of log2: a range check needs no more)
    const auto exponent = [](double v) {
      return static_cast<double>(static_cast<int>((std::bit_cast<std::uint64_t>(v) >> 52) & 0x7ff) - 1023);
    };
    const double ls = exponent(scale);
    bool in_range = std::isfinite(scale) && scale > 0.0 && std::abs(ls) * static_cast<double>(n) < 900.0;
    for (std::size_t k = 0; k < n && in_range; ++k)
      if (a[k] != 0.0) in_range = std::isfinite(a[k]) && std::abs(exponent(a[k]) + static_cast<double>(k) * ls) < 900.0;
    if (in_range) {
      double pk = 1.0, m = 0.0;
      for (std::size_t k = 0; k < n; ++k, pk *= scale) {
        c[k] = a[k] * pk;
        m = std::max(m, std::abs(c[k]));
      }
      if (m == 0.0) return -kInf;
      for (std::size_t k = 0; k < n; ++k) c[k] /= m;
      return std::log(m);
    }
  }
  // Else each term as a mantissa and a power of two.
  int small[64];
  std::vector<int> large;
  int* e = small;
  if (n > std::size(small)) {
    large.resize(n);
    e = large.data();
  }
  int es = 0;
  const double ms = std::frexp(scale, &es);
  double pm = 1.0;  // scale^k = pm 2^pe
  long pe = 0;
  long emax = std::numeric_limits<long>::min();
  for (std::size_t k = 0; k < n; ++k) {
    if (a[k] != 0.0) {
      int ea = 0, et = 0;
      const double ma = std::frexp(a[k], &ea);
      c[k] = std::frexp(ma * pm, &et);
      const long ek = ea + pe + et;
      e[k] = static_cast<int>(std::clamp<long>(ek, -1000000, 1000000));
      emax = std::max(emax, ek);
    }
    int ep = 0;
    pm = std::frexp(pm * ms, &ep);
    pe += es + ep;
  }
  if (emax == std::numeric_limits<long>::min()) return -kInf;
  double m = 0.0;
  for (std::size_t k = 0; k < n; ++k)
    if (c[k] != 0.0) {
      c[k] = std::ldexp(c[k], static_cast<int>(std::max<long>(e[k] - emax, -100000)));
      m = std::max(m, std::abs(c[k]));
    }
  for (std::size_t k = 0; k < n; ++k) c[k] /= m;
  return static_cast<double>(emax) * std::numbers::ln2 + std::log(m);
}

namespace {
Polynomial scaled_normalized(const Polynomial& p, double scale, double* log_divisor) {
  std::vector<double> c(p.ascending().size());
  *log_divisor = scale_normalized(p.ascending(), scale, c);
  return Polynomial::from_ascending(std::move(c));
}

// p / max |p_k|, the log of the divisor added to *log_ratio with the given sign.
Polynomial normalized(Polynomial p, double sign, double* log_ratio) {
  double m = 0.0;
  for (double c : p.ascending()) m = std::max(m, std::abs(c));
  if (m == 0.0) return p;
  *log_ratio += sign * std::log(m);
  p *= 1.0 / m;
  return p;
}
}  // namespace

ExpandedLoop expand(const TransferFunction& l, double scale) {
  ExpandedLoop e;
  e.scale = scale;
  double ln = 0.0, ld = 0.0;
  e.num = scaled_normalized(l.num(), scale, &ln);
  e.den = scaled_normalized(l.den(), scale, &ld);
  e.log_ratio = e.num.is_zero() ? -kInf : ln - ld;
  return e;
}

ExpandedLoop series(const ExpandedLoop& a, const ExpandedLoop& b) {
  assert(a.scale == b.scale);
  ExpandedLoop e;
  e.scale = a.scale;
  e.log_ratio = a.log_ratio + b.log_ratio;
  e.negative = a.negative != b.negative;
  e.num = normalized(a.num * b.num, 1.0, &e.log_ratio);
  e.den = normalized(a.den * b.den, -1.0, &e.log_ratio);
  return e;
}

AxisLoop::AxisLoop(const Zpk& l) : l_(l), tau_(l.sampled() ? 0.0 : l.delay_s) {
  log_k_ = l.log_gain;
  k_negative_ = l.negative;
  r_min_ = kInf;
  r_max_ = 0.0;
  auto add = [&](const C& r, double sign) {
    if (r == 0.0) {
      nu_ += static_cast<int>(sign);
      return;
    }
    const double m = std::abs(r);
    f_.push_back({r.real(), r.imag(), std::norm(r), std::log(m), sign});
    // K = k prod(-z) / prod(-p) over the nonzero roots; a real root's -r carries a sign.
    log_k_ += sign * std::log(m);
    if (r.imag() == 0.0 && r.real() > 0.0) k_negative_ = !k_negative_;
    if (r.real() == 0.0 && r.imag() > 0.0) singular_.push_back(r.imag());
    r_min_ = std::min(r_min_, m);
    r_max_ = std::max(r_max_, m);
    inv_sum_ += 1.0 / m;
    sum_ += m;
  };
  for (const C& z : l.zeros) add(z, 1.0);
  for (const C& p : l.poles) add(p, -1.0);
  if (f_.empty()) r_min_ = r_max_ = 1.0;
  std::sort(singular_.begin(), singular_.end());
  singular_.erase(std::unique(singular_.begin(), singular_.end()), singular_.end());
  rel_degree_ = static_cast<int>(l.zeros.size()) - static_cast<int>(l.poles.size());
  phase0_ = nu_ * 0.5 * std::numbers::pi + (k_negative_ ? -std::numbers::pi : 0.0);
}

double AxisLoop::log_mag(double y) const noexcept {
  double g = log_k_;
  if (nu_ != 0) g += nu_ * std::log(y);
  for (const auto& f : f_) {
    const double t = y - f.b;
    g += f.sign * (0.5 * std::log(f.a * f.a + t * t) - f.log_abs);
  }
  return g;
}

double AxisLoop::phase(double y) const noexcept {
  double p = phase0_ - tau_ * y;
  for (const auto& f : f_) p += f.sign * angle(f.a, f.b, f.abs2, y);
  return p;
}

double AxisLoop::dlog_mag(double y) const noexcept {
  double d = nu_ != 0 ? nu_ / y : 0.0;
  for (const auto& f : f_) {
    const double t = y - f.b;
    d += f.sign * t / (f.a * f.a + t * t);
  }
  return d;
}

double AxisLoop::dphase(double y) const noexcept {
  double d = -tau_;
  for (const auto& f : f_) {
    const double t = y - f.b;
    d += f.sign * (-f.a) / (f.a * f.a + t * t);
  }
  return d;
}

std::complex<double> AxisLoop::value(double y) const noexcept { return std::polar(std::exp(log_mag(y)), phase(y)); }

namespace {

// [lo, hi] += sign * [flo, fhi] (a zero's range added, a pole's subtracted).
void add_range(double& lo, double& hi, double flo, double fhi, double sign) noexcept {
  if (sign > 0) {
    lo += flo;
    hi += fhi;
  } else {
    lo -= fhi;
    hi -= flo;
  }
}

}  // namespace

std::pair<double, double> AxisLoop::log_mag_range(double y0, double y1) const noexcept {
  // Above a root's modulus its term is taken as ln y plus its departure from that asymptote,
  // 0.5 ln(a^2 + (y - b)^2) - ln y, whose range is narrow; the ln y parts of all such terms are
  // summed first and ranged once. Ranged term by term, 13 zeros and 13 poles far above their
  // moduli (a sampled loop near Nyquist) gave an enclosure 26 times the interval's width in ln y
  // wide where the loop is flat, and the peak search could not close.
  double lo = log_k_, hi = log_k_;
  int slope = nu_;  // the coefficient of ln y
  for (const auto& f : f_) {
    const double t0 = y0 - f.b, t1 = y1 - f.b;
    const double q0 = f.a * f.a + t0 * t0, q1 = f.a * f.a + t1 * t1;
    double mlo, mhi;
    if (y0 * y0 >= f.abs2) {
      // h(y) = 0.5 ln q - ln y; h' = (y b - |c|^2) / (y q): an extremum at y = |c|^2 / b.
      const double h0 = 0.5 * std::log(q0) - std::log(y0), h1 = 0.5 * std::log(q1) - std::log(y1);
      mlo = std::min(h0, h1);
      mhi = std::max(h0, h1);
      if (f.b > 0.0) {
        const double ys = f.abs2 / f.b;
        if (ys > y0 && ys < y1) {
          const double ts = ys - f.b;
          const double hs = 0.5 * std::log(f.a * f.a + ts * ts) - std::log(ys);
          mlo = std::min(mlo, hs);
          mhi = std::max(mhi, hs);
        }
      }
      mlo -= f.log_abs;
      mhi -= f.log_abs;
      slope += static_cast<int>(f.sign);
    } else {
      const double qmin = (t0 <= 0.0 && t1 >= 0.0) ? f.a * f.a : std::min(q0, q1);
      const double qmax = std::max(q0, q1);
      mlo = 0.5 * std::log(qmin) - f.log_abs;
      mhi = 0.5 * std::log(qmax) - f.log_abs;
    }
    add_range(lo, hi, mlo, mhi, f.sign);
  }
  if (slope != 0) {
    const double a = slope * std::log(y0), b = slope * std::log(y1);
    lo += std::min(a, b);
    hi += std::max(a, b);
  }
  return padded(lo, hi, static_cast<double>(f_.size()));
}

std::pair<double, double> AxisLoop::phase_range(double y0, double y1) const noexcept {
  double lo = phase0_ - tau_ * y1, hi = phase0_ - tau_ * y0;
  for (const auto& f : f_) {
    if (f.a == 0.0 && y0 <= f.b && y1 >= f.b && f.b != 0.0) return {-kInf, kInf};  // the jump at an axis root
    const double p0 = angle(f.a, f.b, f.abs2, y0), p1 = angle(f.a, f.b, f.abs2, y1);
    const double plo = std::min(p0, p1), phi = std::max(p0, p1);
    add_range(lo, hi, plo, phi, f.sign);
  }
  return padded(lo, hi, static_cast<double>(f_.size()));
}

std::pair<double, double> AxisLoop::dlog_mag_range(double y0, double y1) const noexcept {
  double lo = 0.0, hi = 0.0;
  if (nu_ != 0) {
    const double a = nu_ / y0, b = nu_ / y1;
    lo += std::min(a, b);
    hi += std::max(a, b);
  }
  for (const auto& f : f_) {
    const double t0 = y0 - f.b, t1 = y1 - f.b;
    double flo, fhi;
    if (f.a == 0.0) {
      if (t0 <= 0.0 && t1 >= 0.0) return {-kInf, kInf};
      flo = std::min(1.0 / t0, 1.0 / t1);
      fhi = std::max(1.0 / t0, 1.0 / t1);
    } else {
      const double a2 = f.a * f.a, aa = std::abs(f.a);
      const double v0 = t0 / (a2 + t0 * t0), v1 = t1 / (a2 + t1 * t1);
      flo = std::min(v0, v1);
      fhi = std::max(v0, v1);
      if (t0 <= aa && aa <= t1) fhi = std::max(fhi, 0.5 / aa);
      if (t0 <= -aa && -aa <= t1) flo = std::min(flo, -0.5 / aa);
    }
    add_range(lo, hi, flo, fhi, f.sign);
  }
  return padded(lo, hi, static_cast<double>(f_.size()));
}

std::pair<double, double> AxisLoop::dphase_range(double y0, double y1) const noexcept {
  double lo = -tau_, hi = -tau_;
  for (const auto& f : f_) {
    const double t0 = y0 - f.b, t1 = y1 - f.b;
    if (f.a == 0.0) {
      if (t0 <= 0.0 && t1 >= 0.0 && f.b != 0.0) return {-kInf, kInf};
      continue;  // an axis root's angle is constant off its point
    }
    const double a2 = f.a * f.a;
    const double tc = std::clamp(0.0, t0, t1);
    const double tf = std::max(std::abs(t0), std::abs(t1));
    const double big = std::abs(f.a) / (a2 + tc * tc), small = std::abs(f.a) / (a2 + tf * tf);
    // d/dy of the factor's angle is -a / (a^2 + t^2): its sign is -sign(a).
    add_range(lo, hi, -f.a > 0.0 ? small : -big, -f.a > 0.0 ? big : -small, f.sign);
  }
  return padded(lo, hi, static_cast<double>(f_.size()));
}

}  // namespace loopsmith::lti
