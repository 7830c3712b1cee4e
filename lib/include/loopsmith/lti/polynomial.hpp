// Real polynomials p(s) = a_n s^n + ... + a_1 s + a_0.
//
// Files and constructors speak in descending powers (the MATLAB convention, loopsmith-files(5):
// `den = [0.0007501, 0.01935, 1.0, 0.0]`); inside, coefficients are stored ascending, so that
// coefficient k is the one of s^k. Roots come from the eigenvalues of the companion matrix,
// each then polished by Newton's method on the polynomial itself.
#pragma once

#include <complex>
#include <initializer_list>
#include <span>
#include <vector>

namespace loopsmith::lti {

class Polynomial {
 public:
  /// The zero polynomial (degree -1).
  Polynomial() = default;
  /// From descending coefficients: {1, 2, 3} is s^2 + 2 s + 3. Leading zeros are dropped.
  Polynomial(std::initializer_list<double> descending);
  static Polynomial from_descending(std::span<const double> descending);
  static Polynomial from_ascending(std::vector<double> ascending);
  /// prod (s - r_i) * leading; complex roots must come in conjugate pairs.
  static Polynomial from_roots(std::span<const std::complex<double>> roots, double leading = 1.0);
  static Polynomial constant(double c) { return from_ascending({c}); }
  /// s^k
  static Polynomial monomial(int k, double c = 1.0);

  /// Degree; -1 for the zero polynomial.
  int degree() const noexcept { return static_cast<int>(a_.size()) - 1; }
  bool is_zero() const noexcept { return a_.empty(); }
  /// Coefficient of s^k (0 beyond the degree).
  double operator[](int k) const noexcept {
    return k >= 0 && k < static_cast<int>(a_.size()) ? a_[static_cast<std::size_t>(k)] : 0.0;
  }
  double leading() const noexcept { return a_.empty() ? 0.0 : a_.back(); }
  const std::vector<double>& ascending() const noexcept { return a_; }
  std::vector<double> descending() const;

  double operator()(double s) const noexcept;
  std::complex<double> operator()(std::complex<double> s) const noexcept;

  Polynomial derivative() const;
  /// p(c s): coefficient k scaled by c^k.
  Polynomial scaled_argument(double c) const;
  /// Number of roots at s = 0 (trailing zero coefficients, exactly).
  int roots_at_origin() const noexcept;
  /// p(s) / s^k for k <= roots_at_origin().
  Polynomial deflate_origin(int k) const;

  /// All complex roots (degree many), companion-matrix eigenvalues polished by Newton.
  std::vector<std::complex<double>> roots() const;

  Polynomial& operator+=(const Polynomial& o);
  Polynomial& operator-=(const Polynomial& o);
  Polynomial& operator*=(double c);
  friend Polynomial operator+(Polynomial a, const Polynomial& b) { return a += b; }
  friend Polynomial operator-(Polynomial a, const Polynomial& b) { return a -= b; }
  friend Polynomial operator*(const Polynomial& a, const Polynomial& b);
  friend Polynomial operator*(Polynomial a, double c) { return a *= c; }
  friend Polynomial operator*(double c, Polynomial a) { return a *= c; }
  friend bool operator==(const Polynomial&, const Polynomial&) = default;

  /// Quotient and remainder of a / b (b nonzero).
  struct DivMod;
  static DivMod divmod(const Polynomial& a, const Polynomial& b);

 private:
  void trim() noexcept;
  std::vector<double> a_;  // ascending: a_[k] multiplies s^k
};

struct Polynomial::DivMod {
  Polynomial quotient;
  Polynomial remainder;
};

/// Newton-polish one complex root of p (a few iterations, keeps the better point).
std::complex<double> polish_root(const Polynomial& p, std::complex<double> z, int iterations = 4);

}  // namespace loopsmith::lti
