#include "loopsmith/model/nonlinearity.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <fmt/format.h>
#include <numbers>
#include <sstream>

#include "loopsmith/error.hpp"

namespace loopsmith::model {

namespace {

// ---- elements ---------------------------------------------------------------------------

class Relay final : public Nonlinearity {
 public:
  explicit Relay(double M) : M_(M) {}
  std::string name() const override { return fmt::format("relay:{}", M_); }
  ElementState rest(double x) const override { return {x, x >= 0 ? M_ : -M_, x >= 0 ? 1 : -1}; }
  ElementState step(const ElementState&, double x) const override { return rest(x); }
  std::optional<std::complex<double>> analytic_df(double A) const override { return 4.0 * M_ / (std::numbers::pi * A); }

 private:
  double M_;
};

class HysteresisRelay final : public Nonlinearity {
 public:
  HysteresisRelay(double M, double h) : M_(M), h_(h) {}
  std::string name() const override { return fmt::format("hysteresis:{},{}", M_, h_); }
  ElementState rest(double x) const override { return {x, x > -h_ ? M_ : -M_, x > -h_ ? 1 : -1}; }
  ElementState step(const ElementState& s, double x) const override {
    ElementState n = s;
    n.x = x;
    if (s.mode < 0 && x > h_) n = {x, M_, 1};
    if (s.mode > 0 && x < -h_) n = {x, -M_, -1};
    return n;
  }
  std::optional<std::complex<double>> analytic_df(double A) const override {
    if (A <= h_) return 0.0;
    const double q = h_ / A;
    return 4.0 * M_ / (std::numbers::pi * A) * std::complex<double>(std::sqrt(1.0 - q * q), -q);
  }
  double threshold() const override { return h_; }

 private:
  double M_, h_;
};

class Deadzone final : public Nonlinearity {
 public:
  explicit Deadzone(double d) : d_(d) {}
  std::string name() const override { return fmt::format("deadzone:{}", d_); }
  ElementState rest(double x) const override {
    if (x > d_) return {x, x - d_, 1};
    if (x < -d_) return {x, x + d_, -1};
    return {x, 0.0, 0};
  }
  ElementState step(const ElementState&, double x) const override { return rest(x); }
  std::optional<std::complex<double>> analytic_df(double A) const override {
    if (A <= d_) return 0.0;
    const double q = d_ / A;
    return 1.0 - 2.0 / std::numbers::pi * (std::asin(q) + q * std::sqrt(1.0 - q * q));
  }
  double threshold() const override { return d_; }

 private:
  double d_;
};

class Saturation final : public Nonlinearity {
 public:
  explicit Saturation(double a) : a_(a) {}
  std::string name() const override { return fmt::format("saturation:{}", a_); }
  ElementState rest(double x) const override {
    if (x > a_) return {x, a_, 1};
    if (x < -a_) return {x, -a_, -1};
    return {x, x, 0};
  }
  ElementState step(const ElementState&, double x) const override { return rest(x); }
  std::optional<std::complex<double>> analytic_df(double A) const override {
    if (A <= a_) return 1.0;
    const double q = a_ / A;
    return 2.0 / std::numbers::pi * (std::asin(q) + q * std::sqrt(1.0 - q * q));
  }

 private:
  double a_;
};

// Backlash and stick-slip share one machine: modes 0 stuck (y held), +1 driving up (y = x - d),
// -1 driving down (y = x + d); stuck breaks free at |x - y| > r d, landing at deflection d.
class StickSlip : public Nonlinearity {
 public:
  StickSlip(double d, double r) : law_{d, r} {}
  std::string name() const override { return law_.r == 1.0 ? fmt::format("backlash:{}", law_.d) : fmt::format("stick-slip:{},{}", law_.d, law_.r); }
  ElementState rest(double x) const override { return {x, x - law_.d, 1}; }
  bool output_is_joint() const override { return true; }
  ElementState step(const ElementState& s, double x) const override { return law_.step(s, x); }
  std::optional<std::complex<double>> analytic_df(double A) const override {
    const double beta = law_.d / A;
    if ((1.0 + law_.r) * beta >= 2.0) return 0.0;
    const double s1 = -1.0 + (1.0 + law_.r) * beta;
    const double t1 = std::asin(s1);
    const double c1 = std::sqrt(std::max(0.0, 1.0 - s1 * s1));
    const double re = 2.0 / std::numbers::pi * ((1.0 - 2.0 * beta) * c1 + std::numbers::pi / 4.0 - t1 / 2.0 + std::sin(2.0 * t1) / 4.0);
    const double im = 2.0 / std::numbers::pi * (2.0 * beta * s1 - 0.5 * (1.0 + s1) * (1.0 + s1));
    return std::complex<double>(re, im);
  }
  double threshold() const override { return 0.5 * (1.0 + law_.r) * law_.d; }
  double output_amplitude(double A) const override { return A > threshold() ? A - law_.d : 0.0; }

 private:
  StickSlipLaw law_;
};

class PiecewiseLinear final : public Nonlinearity {
 public:
  explicit PiecewiseLinear(std::vector<std::pair<double, double>> p) : p_(std::move(p)) {}
  std::string name() const override {
    std::string s = "table:";
    for (std::size_t i = 0; i < p_.size(); ++i) s += fmt::format("{}{}:{}", i ? "," : "", p_[i].first, p_[i].second);
    return s;
  }
  ElementState rest(double x) const override {
    const double ax = std::abs(x);
    double xa = 0.0, ya = 0.0;
    int seg = 0;
    for (; seg < static_cast<int>(p_.size()) && ax > p_[static_cast<std::size_t>(seg)].first; ++seg) {
      xa = p_[static_cast<std::size_t>(seg)].first;
      ya = p_[static_cast<std::size_t>(seg)].second;
    }
    double slope;
    if (seg < static_cast<int>(p_.size())) {
      const auto& [xb, yb] = p_[static_cast<std::size_t>(seg)];
      slope = (yb - ya) / (xb - xa);
    } else {
      const std::size_t n = p_.size();
      const double x0 = n >= 2 ? p_[n - 2].first : 0.0, y0 = n >= 2 ? p_[n - 2].second : 0.0;
      slope = (p_[n - 1].second - y0) / (p_[n - 1].first - x0);
    }
    const double y = ya + slope * (ax - xa);
    return {x, x >= 0 ? y : -y, x >= 0 ? seg + 1 : -(seg + 1)};
  }
  ElementState step(const ElementState&, double x) const override { return rest(x); }

 private:
  std::vector<std::pair<double, double>> p_;
};

// 16-point Gauss-Legendre nodes and weights on [-1, 1].
constexpr std::array<double, 8> kGLx = {0.0950125098376374, 0.2816035507792589, 0.4580167776572274,
                                        0.6178762444026438, 0.7554044083550030, 0.8656312023878318,
                                        0.9445750230732326, 0.9894009349916499};
constexpr std::array<double, 8> kGLw = {0.1894506104550685, 0.1826034150449236, 0.1691565193950025,
                                        0.1495959888165767, 0.1246289712555339, 0.0951585116824928,
                                        0.0622535239386479, 0.0271524594117541};

}  // namespace

int hermite_turning_pieces(double p0, double p1, double v0, double v1, double ends[3]) {
  // Turning points: the roots in (0, 1) of the path's derivative, a quadratic.
  const double a = 6 * p0 + 3 * v0 - 6 * p1 + 3 * v1, b = -6 * p0 - 4 * v0 + 6 * p1 - 2 * v1, c = v0;
  int n = 0;
  const auto keep = [&](double r) {
    if (r > 0.0 && r < 1.0) ends[n++] = r;
  };
  if (a != 0.0) {
    const double disc = b * b - 4 * a * c;
    if (disc > 0.0) {
      const double q = -0.5 * (b + std::copysign(std::sqrt(disc), b));
      keep(q / a);
      if (q != 0.0) keep(c / q);
    }
  } else if (b != 0.0) {
    keep(-c / b);
  }
  if (n == 2 && ends[0] > ends[1]) std::swap(ends[0], ends[1]);
  ends[n++] = 1.0;
  return n;
}

ElementState follow_hermite(const Nonlinearity& element, ElementState s, double p0, double p1, double v0, double v1) {
  double ends[3];
  const int n = hermite_pieces(p0, p1, v0, v1, ends);
  for (int i = 0; i + 1 < n; ++i) s = element.step(s, hermite_at(ends[i], p0, p1, v0, v1));
  return element.step(s, p1);
}

double Nonlinearity::output_amplitude(double A) const {
  // Half the peak-to-peak output over one period, from the same march as the describing function.
  ElementState s = rest(-A);
  double lo = 1e300, hi = -1e300;
  const int n = 4096;
  for (int pass = 0; pass < 2; ++pass)
    for (int k = 1; k <= n; ++k) {
      s = step(s, A * std::sin(-std::numbers::pi / 2 + 2 * std::numbers::pi * k / n));
      if (pass == 1) {
        lo = std::min(lo, s.y);
        hi = std::max(hi, s.y);
      }
    }
  return 0.5 * (hi - lo);
}

std::complex<double> numeric_describing_function(const Nonlinearity& e, double A) {
  // March theta over [-pi/2, 3pi/2): x = A sin(theta) is monotonic on each half, and the grid
  // puts the turning points on nodes. One period to settle, one to integrate.
  const int per_half = 256;
  auto x_of = [&](double th) { return A * std::sin(th); };
  ElementState s = e.rest(-A);
  // Settle: one full period.
  for (int k = 1; k <= 2 * per_half; ++k) s = e.step(s, x_of(-std::numbers::pi / 2 + std::numbers::pi * k / per_half));
  double a1 = 0.0, b1 = 0.0;
  auto integrate = [&](const ElementState& from, double ta, double tb) {
    // The output on [ta, tb] stays on from's branch: evaluate it by stepping from `from`.
    const double mid = 0.5 * (ta + tb), half = 0.5 * (tb - ta);
    for (std::size_t i = 0; i < kGLx.size(); ++i)
      for (double sg : {-1.0, 1.0}) {
        const double th = mid + sg * half * kGLx[i];
        const double y = e.step(from, x_of(th)).y;
        a1 += kGLw[i] * half * y * std::sin(th);
        b1 += kGLw[i] * half * y * std::cos(th);
      }
  };
  for (int k = 0; k < 2 * per_half; ++k) {
    double ta = -std::numbers::pi / 2 + std::numbers::pi * k / per_half;
    const double tb = -std::numbers::pi / 2 + std::numbers::pi * (k + 1) / per_half;
    for (int events = 0; events < 16; ++events) {
      const ElementState end = e.step(s, x_of(tb));
      if (end.mode == s.mode) {
        integrate(s, ta, tb);
        s = end;
        break;
      }
      // A change of branch inside (ta, tb]: bisect for where it happens.
      double lo = ta, hi = tb;
      while (hi - lo > 1e-15 * std::max(1.0, std::abs(hi))) {
        const double m = 0.5 * (lo + hi);
        if (e.step(s, x_of(m)).mode == s.mode) lo = m; else hi = m;
        if (m == lo && m == hi) break;
      }
      integrate(s, ta, lo);
      s = e.step(s, x_of(hi));
      ta = hi;
    }
  }
  return std::complex<double>(a1, b1) / (std::numbers::pi * A);
}

std::complex<double> describing_function(const Nonlinearity& e, double A) {
  if (auto n = e.analytic_df(A)) return *n;
  return numeric_describing_function(e, A);
}

std::unique_ptr<Nonlinearity> make_relay(double M) { return std::make_unique<Relay>(M); }
std::unique_ptr<Nonlinearity> make_hysteresis_relay(double M, double h) { return std::make_unique<HysteresisRelay>(M, h); }
std::unique_ptr<Nonlinearity> make_deadzone(double d) { return std::make_unique<Deadzone>(d); }
std::unique_ptr<Nonlinearity> make_saturation(double a) { return std::make_unique<Saturation>(a); }
std::unique_ptr<Nonlinearity> make_backlash(double b) { return std::make_unique<StickSlip>(b, 1.0); }
std::unique_ptr<Nonlinearity> make_stick_slip(double d, double r) { return std::make_unique<StickSlip>(d, r); }
std::unique_ptr<Nonlinearity> make_piecewise_linear(std::vector<std::pair<double, double>> p) {
  return std::make_unique<PiecewiseLinear>(std::move(p));
}

}  // namespace loopsmith::model
