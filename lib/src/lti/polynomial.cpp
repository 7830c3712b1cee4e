#include "loopsmith/lti/polynomial.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

#include "loopsmith/lti/state_space.hpp"

namespace loopsmith::lti {

Polynomial::Polynomial(std::initializer_list<double> descending)
    : a_(descending.begin(), descending.end()) {
  std::reverse(a_.begin(), a_.end());
  trim();
}

Polynomial Polynomial::from_descending(std::span<const double> descending) {
  Polynomial p;
  p.a_.assign(descending.rbegin(), descending.rend());
  p.trim();
  return p;
}

Polynomial Polynomial::from_ascending(std::vector<double> ascending) {
  Polynomial p;
  p.a_ = std::move(ascending);
  p.trim();
  return p;
}

Polynomial Polynomial::from_roots(std::span<const std::complex<double>> roots, double leading) {
  std::vector<std::complex<double>> c{1.0};
  for (const auto& r : roots) {
    c.push_back(0.0);
    for (std::size_t k = c.size() - 1; k > 0; --k) c[k] = c[k - 1] - r * c[k];
    c[0] = -r * c[0];
  }
  std::vector<double> a(c.size());
  for (std::size_t k = 0; k < c.size(); ++k) a[k] = leading * c[k].real();
  return from_ascending(std::move(a));
}

Polynomial Polynomial::monomial(int k, double c) {
  assert(k >= 0);
  std::vector<double> a(static_cast<std::size_t>(k) + 1, 0.0);
  a.back() = c;
  return from_ascending(std::move(a));
}

std::vector<double> Polynomial::descending() const { return {a_.rbegin(), a_.rend()}; }

double Polynomial::operator()(double s) const noexcept {
  double v = 0.0;
  for (auto it = a_.rbegin(); it != a_.rend(); ++it) v = v * s + *it;
  return v;
}

std::complex<double> Polynomial::operator()(std::complex<double> s) const noexcept {
  std::complex<double> v = 0.0;
  for (auto it = a_.rbegin(); it != a_.rend(); ++it) v = v * s + *it;
  return v;
}

Polynomial Polynomial::derivative() const {
  if (a_.size() <= 1) return {};
  std::vector<double> d(a_.size() - 1);
  for (std::size_t k = 1; k < a_.size(); ++k) d[k - 1] = static_cast<double>(k) * a_[k];
  return from_ascending(std::move(d));
}

Polynomial Polynomial::scaled_argument(double c) const {
  std::vector<double> b(a_);
  double f = 1.0;
  for (auto& x : b) {
    x *= f;
    f *= c;
  }
  return from_ascending(std::move(b));
}

int Polynomial::roots_at_origin() const noexcept {
  int k = 0;
  while (k < static_cast<int>(a_.size()) && a_[static_cast<std::size_t>(k)] == 0.0) ++k;
  return k;
}

Polynomial Polynomial::deflate_origin(int k) const {
  assert(k <= roots_at_origin());
  return from_ascending({a_.begin() + k, a_.end()});
}

std::complex<double> polish_root(const Polynomial& p, std::complex<double> z, int iterations) {
  const Polynomial dp = p.derivative();
  std::complex<double> best = z;
  double best_res = std::abs(p(z));
  for (int i = 0; i < iterations && best_res > 0.0; ++i) {
    const std::complex<double> d = dp(z);
    if (d == 0.0) break;
    z -= p(z) / d;
    const double res = std::abs(p(z));
    if (!(res < best_res)) break;
    best = z;
    best_res = res;
  }
  return best;
}


std::vector<std::complex<double>> Polynomial::roots() const {
  std::vector<std::complex<double>> r;
  const int n0 = roots_at_origin();
  for (int i = 0; i < n0; ++i) r.emplace_back(0.0, 0.0);
  const Polynomial q = deflate_origin(n0);
  const int n = q.degree();
  if (n <= 0) return r;
  if (n == 1) {
    r.emplace_back(-q[0] / q[1], 0.0);
    return r;
  }
  // The variable scaled, s = sigma t, sigma the geometric mean of the root moduli (|q_0/q_n|^(1/n)),
  // by logarithms so that no coefficient overflows: the scaled coefficients are balanced about 1.
  const double log_sigma = (std::log(std::abs(q[0])) - std::log(std::abs(q[n]))) / n;
  std::vector<double> b(static_cast<std::size_t>(n) + 1);
  double log_max = -std::numeric_limits<double>::infinity();
  for (int k = 0; k <= n; ++k)
    if (q[k] != 0.0) log_max = std::max(log_max, std::log(std::abs(q[k])) + k * log_sigma);
  for (int k = 0; k <= n; ++k)
    b[static_cast<std::size_t>(k)] =
        q[k] == 0.0 ? 0.0 : std::copysign(std::exp(std::log(std::abs(q[k])) + k * log_sigma - log_max), q[k]);
  // Companion matrix of the monic scaled polynomial, balanced, then its eigenvalues.
  Eigen::MatrixXd c = Eigen::MatrixXd::Zero(n, n);
  for (int i = 1; i < n; ++i) c(i, i - 1) = 1.0;
  for (int i = 0; i < n; ++i) c(i, n - 1) = -b[static_cast<std::size_t>(i)] / b[static_cast<std::size_t>(n)];
  const std::vector<std::complex<double>> ev = eigenvalues(c);  // balanced
  const double sigma = std::exp(log_sigma);
  const Polynomial scaled = Polynomial::from_ascending(b);
  std::vector<std::complex<double>> found;
  for (int i = 0; i < n; ++i) {
    // Newton-polished on the scaled polynomial (balanced: its evaluation keeps the digits).
    std::complex<double> t = polish_root(scaled, ev[i]);
    if (std::abs(t.imag()) <= 1e-14 * std::abs(t)) t = {t.real(), 0.0};
    found.push_back(t * sigma);
  }
  // Conjugate pairs made exact: each complex root and its mate share their parts.
  std::vector<bool> used(found.size(), false);
  for (std::size_t i = 0; i < found.size(); ++i) {
    if (used[i] || found[i].imag() <= 0.0) continue;
    std::size_t best = found.size();
    double d = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < found.size(); ++j)
      if (!used[j] && j != i && found[j].imag() < 0.0 && std::abs(found[j] - std::conj(found[i])) < d) {
        d = std::abs(found[j] - std::conj(found[i]));
        best = j;
      }
    if (best == found.size()) continue;
    const std::complex<double> m(0.5 * (found[i].real() + found[best].real()), 0.5 * (found[i].imag() - found[best].imag()));
    found[i] = m;
    found[best] = std::conj(m);
    used[i] = used[best] = true;
  }
  r.insert(r.end(), found.begin(), found.end());
  // A stable order: by real part, then imaginary part.
  std::sort(r.begin(), r.end(), [](auto x, auto y) {
    return x.real() != y.real() ? x.real() < y.real() : x.imag() < y.imag();
  });
  return r;
}

Polynomial& Polynomial::operator+=(const Polynomial& o) {
  if (o.a_.size() > a_.size()) a_.resize(o.a_.size(), 0.0);
  for (std::size_t k = 0; k < o.a_.size(); ++k) a_[k] += o.a_[k];
  trim();
  return *this;
}

Polynomial& Polynomial::operator-=(const Polynomial& o) {
  if (o.a_.size() > a_.size()) a_.resize(o.a_.size(), 0.0);
  for (std::size_t k = 0; k < o.a_.size(); ++k) a_[k] -= o.a_[k];
  trim();
  return *this;
}

Polynomial& Polynomial::operator*=(double c) {
  for (auto& x : a_) x *= c;
  trim();
  return *this;
}

Polynomial operator*(const Polynomial& a, const Polynomial& b) {
  if (a.is_zero() || b.is_zero()) return {};
  std::vector<double> c(a.a_.size() + b.a_.size() - 1, 0.0);
  for (std::size_t i = 0; i < a.a_.size(); ++i)
    for (std::size_t j = 0; j < b.a_.size(); ++j) c[i + j] += a.a_[i] * b.a_[j];
  return Polynomial::from_ascending(std::move(c));
}

Polynomial::DivMod Polynomial::divmod(const Polynomial& a, const Polynomial& b) {
  assert(!b.is_zero());
  std::vector<double> r = a.a_;
  const int nb = b.degree();
  const int na = a.degree();
  if (na < nb) return {{}, a};
  std::vector<double> q(static_cast<std::size_t>(na - nb) + 1, 0.0);
  for (int k = na - nb; k >= 0; --k) {
    const double c = r[static_cast<std::size_t>(k + nb)] / b.leading();
    q[static_cast<std::size_t>(k)] = c;
    for (int j = 0; j <= nb; ++j) r[static_cast<std::size_t>(k + j)] -= c * b[j];
    r[static_cast<std::size_t>(k + nb)] = 0.0;
  }
  r.resize(static_cast<std::size_t>(nb));
  return {from_ascending(std::move(q)), from_ascending(std::move(r))};
}

void Polynomial::trim() noexcept {
  while (!a_.empty() && a_.back() == 0.0) a_.pop_back();
}

}  // namespace loopsmith::lti
