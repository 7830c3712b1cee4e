#include "loopsmith/lti/state_space.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <numbers>

#include "loopsmith/error.hpp"
#include "lti/balance.hpp"
#include "detail/dense.hpp"

namespace loopsmith::lti {

namespace dense = ::loopsmith::detail::dense;

namespace {

using C = std::complex<double>;
using Eigen::MatrixXd;
using Eigen::VectorXd;
constexpr double kInf = std::numeric_limits<double>::infinity();

// One real section of a cascade: (A, B, C, D) of order 1 or 2.
StateSpaceModel section(const MatrixXd& A, const VectorXd& B, const Eigen::RowVectorXd& Cr, double D) {
  return {A, B, Cr, D};
}

// A complex pole pair p = sigma + j omega over a numerator of degree <= 2 given by its roots.
StateSpaceModel pair_section(C p, const std::vector<C>& zeros) {
  const double s = p.real(), w = std::abs(p.imag());
  MatrixXd A(2, 2);
  A << s, w, -w, s;
  VectorXd B(2);
  B << 0.0, 1.0;
  // (lambda I - A)^-1 B = [w; lambda - s] / ((lambda - s)^2 + w^2).
  Eigen::RowVectorXd Cr(2);
  double D = 0.0;
  if (zeros.empty()) {
    Cr << 1.0 / w, 0.0;
  } else if (zeros.size() == 1) {
    const double z = zeros[0].real();  // lambda - z = (lambda - s) + (s - z)
    Cr << (s - z) / w, 1.0;
  } else {
    // n(lambda) = lambda^2 + n1 lambda + n0 over d = lambda^2 - 2 s lambda + |p|^2:
    // 1 + ((n1 + 2 s) lambda + (n0 - |p|^2)) / d, the differences formed root by root.
    const C z0 = zeros[0], z1 = zeros[1];
    const double n1 = -(z0 + z1).real();
    double c1 = n1 + 2.0 * s, c0;
    if (z0.imag() != 0.0) {  // a conjugate pair a +- jb: n0 - |p|^2 = (a - s)(a + s) + (b - w)(b + w)
      const double a = z0.real(), b = std::abs(z0.imag());
      c0 = (a - s) * (a + s) + (b - w) * (b + w);
    } else {
      c0 = (z0 * z1).real() - (s * s + w * w);
    }
    Cr << (c0 + c1 * s) / w, c1;
    D = 1.0;
  }
  return section(A, B, Cr, D);
}

// A real pole r over at most one real zero.
StateSpaceModel real_section(double r, const std::vector<C>& zeros) {
  MatrixXd A(1, 1);
  A << r;
  VectorXd B(1);
  B << 1.0;
  Eigen::RowVectorXd Cr(1);
  if (zeros.empty()) {
    Cr << 1.0;
    return section(A, B, Cr, 0.0);
  }
  Cr << r - zeros[0].real();  // (lambda - z)/(lambda - r) = 1 + (r - z)/(lambda - r)
  return section(A, B, Cr, 1.0);
}

// Two real poles over a numerator of degree 2 that is a complex pair (or two reals): the 2x2
// controllable canonical form, acceptable at order 2.
StateSpaceModel real_pair_section(double r0, double r1, const std::vector<C>& zeros) {
  const double d1 = -(r0 + r1), d0 = r0 * r1;
  MatrixXd A(2, 2);
  A << 0.0, 1.0, -d0, -d1;
  VectorXd B(2);
  B << 0.0, 1.0;
  Eigen::RowVectorXd Cr(2);
  double n1 = 0.0, n0 = 0.0, D = 0.0;
  if (zeros.size() == 2) {
    n1 = -(zeros[0] + zeros[1]).real();
    n0 = (zeros[0] * zeros[1]).real();
    Cr << n0 - d0, n1 - d1;
    D = 1.0;
  } else if (zeros.size() == 1) {
    Cr << -zeros[0].real(), 1.0;
  } else {
    Cr << 1.0, 0.0;
  }
  return section(A, B, Cr, D);
}

// s2 after s1.
StateSpaceModel cascade(const StateSpaceModel& s1, const StateSpaceModel& s2) {
  const int n1 = s1.order(), n2 = s2.order();
  StateSpaceModel s;
  s.A = MatrixXd::Zero(n1 + n2, n1 + n2);
  s.A.topLeftCorner(n1, n1) = s1.A;
  s.A.bottomRightCorner(n2, n2) = s2.A;
  s.A.bottomLeftCorner(n2, n1) = s2.B * s1.C;
  s.B = VectorXd(n1 + n2);
  s.B << s1.B, s2.B * s1.D;
  s.C = Eigen::RowVectorXd(n1 + n2);
  s.C << s2.D * s1.C, s2.C;
  s.D = s2.D * s1.D;
  return s;
}

double nearest_distance(C a, C b) { return std::abs(a - b); }

}  // namespace

StateSpaceModel realize(const Zpk& l) {
  assert(l.zeros.size() <= l.poles.size() && l.delay_s == 0.0);
  // Roots by kind: complex pairs (upper member), real ones.
  std::vector<C> pc, zc;
  std::vector<double> pr, zr;
  for (const C& p : l.poles) {
    if (p.imag() > 0.0) pc.push_back(p);
    else if (p.imag() == 0.0) pr.push_back(p.real());
  }
  for (const C& z : l.zeros) {
    if (z.imag() > 0.0) zc.push_back(z);
    else if (z.imag() == 0.0) zr.push_back(z.real());
  }
  std::sort(pr.begin(), pr.end());
  std::sort(zr.begin(), zr.end());
  struct Group {
    std::vector<C> poles;  // 1 or 2 (a pair: both members)
    std::vector<C> zeros;
    bool complex_poles = false;
  };
  std::vector<Group> groups;
  for (const C& p : pc) groups.push_back({{p, std::conj(p)}, {}, true});
  // Complex zero pairs need second-order sections: real poles paired for the ones left over.
  std::size_t free_pairs = groups.size();
  std::size_t next_real = 0;
  std::vector<C> zc_left = zc;
  while (zc_left.size() > free_pairs && next_real + 1 < pr.size()) {
    groups.push_back({{C(pr[next_real]), C(pr[next_real + 1])}, {}, false});
    next_real += 2;
    ++free_pairs;
  }
  for (; next_real < pr.size(); ++next_real) groups.push_back({{C(pr[next_real])}, {}, false});
  // Each complex zero pair to the second-order group of nearest poles with room.
  for (const C& z : zc) {
    std::size_t best = groups.size();
    double d = kInf;
    for (std::size_t g = 0; g < groups.size(); ++g)
      if (groups[g].poles.size() == 2 && groups[g].zeros.empty() && nearest_distance(groups[g].poles[0], z) < d) {
        d = nearest_distance(groups[g].poles[0], z);
        best = g;
      }
    assert(best < groups.size());
    groups[best].zeros = {z, std::conj(z)};
  }
  // Each real zero to the group of nearest poles with room.
  for (const double z : zr) {
    std::size_t best = groups.size();
    double d = kInf;
    for (std::size_t g = 0; g < groups.size(); ++g)
      if (groups[g].zeros.size() < groups[g].poles.size() && nearest_distance(groups[g].poles[0], z) < d) {
        d = nearest_distance(groups[g].poles[0], z);
        best = g;
      }
    assert(best < groups.size());
    groups[best].zeros.emplace_back(z, 0.0);
  }
  StateSpaceModel s;
  s.A = MatrixXd(0, 0);
  s.B = VectorXd(0);
  s.C = Eigen::RowVectorXd(0);
  s.D = 1.0;
  bool first = true;
  // Each section scaled to unit gain at its own pole's frequency, so that the couplings between
  // sections (B of one times C of the one before) are of the sections' own size; the loop's gain
  // then at the output where it is representable, spread over the sections only beyond double's
  // range. (Spread evenly always, a gain of 1e102 over 10 sections made couplings of 2e7 that the
  // exponential of a 342 kHz sample could not keep; a cascade is block triangular, and balancing
  // cannot shrink its couplings.)
  std::vector<StateSpaceModel> secs;
  double residual = l.log_gain;
  for (const auto& g : groups) {
    StateSpaceModel sec = g.complex_poles        ? pair_section(g.poles[0], g.zeros)
                          : g.poles.size() == 2 ? real_pair_section(g.poles[0].real(), g.poles[1].real(), g.zeros)
                                                : real_section(g.poles[0].real(), g.zeros);
    const double w = std::abs(g.poles[0]) > 0.0 ? std::abs(g.poles[0]) : 1.0;
    double lg = 0.0;
    for (const C& z : g.zeros) lg += std::log(std::abs(C(0.0, w) - z));
    for (const C& p : g.poles) lg -= std::log(std::abs(C(0.0, w) - p));
    if (std::isfinite(lg)) {
      sec.C *= std::exp(-lg);
      sec.D *= std::exp(-lg);
      residual += lg;
    }
    secs.push_back(std::move(sec));
  }
  const bool spread = !(std::abs(residual) < 600.0);
  const double per = spread && !secs.empty() ? residual / static_cast<double>(secs.size()) : 0.0;
  for (auto& sec : secs) {
    const double k = std::exp(per);
    sec.C *= k;
    sec.D *= k;
    s = first ? sec : cascade(s, sec);
    first = false;
  }
  if (groups.empty()) s.D = std::exp(l.log_gain);
  else if (!spread) {
    s.C *= std::exp(residual);
    s.D *= std::exp(residual);
  }
  if (l.negative) {
    s.C = -s.C;
    s.D = -s.D;
  }
  // Balanced (a diagonal similarity by powers of two, exact): the couplings between sections,
  // which carry the sections' gains, come to the size of the sections' own entries, and the
  // matrix exponential of zoh() keeps its digits (unbalanced, a degree-11 plant at 8 kHz lost
  // four of them).
  if (s.order() > 1) {
    Eigen::VectorXd d;
    detail::balance(s.A, &d);
    s.B = s.B.cwiseQuotient(d);
    s.C = s.C.cwiseProduct(d.transpose());
  }
  return s;
}

namespace {

// The discretization's working forms, in double or (for the sampled plant's factored form)
// long double: 64-bit mantissas keep three more digits of a ZOH near Nyquist, where a plant of
// high relative degree responds with a small difference of large terms.
template <class S>
using Mat = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
template <class S>
using Vec = Eigen::Matrix<S, Eigen::Dynamic, 1>;
template <class S>
using Row = Eigen::Matrix<S, 1, Eigen::Dynamic>;

template <class S>
struct Ss {
  Mat<S> A;
  Vec<S> B;
  Row<S> C;
  S D = 0;
  int order() const noexcept { return static_cast<int>(A.rows()); }
};

template <class S>
struct Dm {
  Mat<S> PhiMinusI;
  Vec<S> Gamma;
  Row<S> C;
  S D = 0;
  int order() const noexcept { return static_cast<int>(PhiMinusI.rows()); }
};

template <class S>
Ss<S> cast_ss(const StateSpaceModel& s) {
  return {s.A.cast<S>(), s.B.cast<S>(), s.C.cast<S>(), static_cast<S>(s.D)};
}

// Psi(t) = int_0^t exp(A s) ds, from exp([[A t, I t], [0, 0]]).
template <class S>
Mat<S> psi(const Mat<S>& A, S t) {
  const int n = static_cast<int>(A.rows());
  Mat<S> M = Mat<S>::Zero(2 * n, 2 * n);
  M.topLeftCorner(n, n) = A * t;
  M.topRightCorner(n, n) = Mat<S>::Identity(n, n) * t;
  return dense::exp(M).topRightCorner(n, n);
}

template <class S>
Dm<S> zoh_of(const Ss<S>& s, double T, double delay) {
  assert(T > 0.0 && delay >= 0.0);
  const int n = s.order();
  const double q_real = std::floor(delay / T + 1e-12);
  const int q = static_cast<int>(q_real);
  double r = delay - q_real * T;
  if (r < 1e-12 * T) r = 0.0;
  const int m = q + (r > 0.0 ? 1 : 0);  // delay states: u[k-1] .. u[k-m]
  const Mat<S> I = Mat<S>::Identity(n, n);
  const Mat<S> psiT = psi<S>(s.A, static_cast<S>(T));
  const Mat<S> E = s.A * psiT;  // Phi - I
  Vec<S> gamma_b, gamma_a;
  if (r == 0.0) {
    gamma_b = psiT * s.B;
    gamma_a = Vec<S>::Zero(n);
  } else {
    const Mat<S> psi_late = psi<S>(s.A, static_cast<S>(T - r)), psi_early = psi<S>(s.A, static_cast<S>(r));
    gamma_b = psi_late * s.B;
    gamma_a = (I + s.A * psi_late) * (psi_early * s.B);
  }
  Dm<S> d;
  const int N = n + m;
  d.PhiMinusI = Mat<S>::Zero(N, N);
  d.PhiMinusI.topLeftCorner(n, n) = E;
  d.Gamma = Vec<S>::Zero(N);
  d.C = Row<S>::Zero(N);
  d.C.head(n) = s.C;
  // The input that reaches the plant now (u[k-q] in the late part of a period, u[k-q-1] early)
  // and where it is held.
  if (q == 0) d.Gamma.head(n) = gamma_b;
  else d.PhiMinusI.block(0, n + q - 1, n, 1) = gamma_b;
  if (r > 0.0) d.PhiMinusI.block(0, n + q, n, 1) = gamma_a;
  if (m > 0) {
    d.Gamma(n) = 1;  // u[k-1] <- u[k]
    for (int i = 1; i < m; ++i) d.PhiMinusI(n + i, n + i - 1) = 1;  // u[k-i-1] <- u[k-i]
    for (int i = 0; i < m; ++i) d.PhiMinusI(n + i, n + i) -= 1;     // the shift has Phi = 0 there
  }
  // y[k] = C x[k] + D (the input applied at t = kT).
  if (r > 0.0) d.C(n + q) = s.D;
  else if (q > 0) d.C(n + q - 1) = s.D;
  else d.D = s.D;
  return d;
}

template <class S>
Ss<S> w_plane_of(const Dm<S>& d, double T) {
  const int n = d.order();
  const Mat<S> IpPhi = d.PhiMinusI + 2 * Mat<S>::Identity(n, n);
  Ss<S> w;
  w.A = (2 / static_cast<S>(T)) * dense::lu_solve(IpPhi, d.PhiMinusI);
  w.B = dense::lu_solve(IpPhi, Mat<S>(d.Gamma));
  // C (I + Phi)^-1 = ((I + Phi)^-T C^T)^T
  const Row<S> cinv = dense::lu_solve(Mat<S>(IpPhi.transpose()), Mat<S>(d.C.transpose())).transpose();
  w.C = (4 / static_cast<S>(T)) * cinv;
  w.D = d.D - cinv.dot(d.Gamma);
  return w;
}

}  // namespace

// Computed in long double and rounded: the simulations step it in double, and a degree-11 plant
// at 8 kHz whose exponential is taken in double responds 3e-3 off at 400 rad/s (1e-14 so).
DiscreteModel zoh(const StateSpaceModel& s, double T, double delay) {
  const Dm<long double> m = zoh_of(cast_ss<long double>(s), T, delay);
  DiscreteModel d;
  d.PhiMinusI = m.PhiMinusI.cast<double>();
  d.Gamma = m.Gamma.cast<double>();
  d.C = m.C.cast<double>();
  d.D = static_cast<double>(m.D);
  d.Phi = d.PhiMinusI + MatrixXd::Identity(d.PhiMinusI.rows(), d.PhiMinusI.cols());
  return d;
}

StateSpaceModel w_plane(const DiscreteModel& d, double T) {
  const Ss<double> w = w_plane_of(Dm<double>{d.PhiMinusI, d.Gamma, d.C, d.D}, T);
  return {w.A, w.B, w.C, w.D};
}

std::vector<C> eigenvalues(const MatrixXd& A, bool balanced) {
  if (A.rows() == 0) return {};
  MatrixXd b = A;
  if (balanced) detail::balance(b);
  const Eigen::VectorXcd e = dense::eigenvalues(b);
  return {e.data(), e.data() + e.size()};
}

namespace {

template <class S>
std::vector<C> zeros_of(const Ss<S>& s) {
  const int n = s.order();
  if (n == 0) return {};
  // Scale B and C to the size of A, so that the pencil is balanced.
  // The frequency scale: |A|, or where A = 0 (integrators alone), the zero of the direct path
  // |B| |C| / |D| (1/s held at T has its w-plane zero at 2/T = |B||C|/|D|).
  using std::abs;
  const S bn = std::max<S>(s.B.cwiseAbs().maxCoeff(), S(1e-300)), cn = std::max<S>(s.C.cwiseAbs().maxCoeff(), S(1e-300));
  S a = s.A.cwiseAbs().maxCoeff();
  if (a == 0 && s.D != 0) a = bn * cn / abs(s.D);
  if (!(a > 0) || !std::isfinite(static_cast<double>(a))) a = 1;
  const S fb = a / bn, fc = a / cn;
  Mat<S> M(n + 1, n + 1), N = Mat<S>::Zero(n + 1, n + 1);
  M.topLeftCorner(n, n) = s.A;
  M.topRightCorner(n, 1) = s.B * fb;
  M.bottomLeftCorner(1, n) = s.C * fc;
  M(n, n) = s.D * fb * fc;
  N.topLeftCorner(n, n).setIdentity();
  const dense::PencilEigenvalues<S> ges = dense::generalized_eigenvalues(M, N);
  const auto& alpha = ges.alphas;
  const auto& beta = ges.betas;
  std::vector<C> z;
  const double big = static_cast<double>(a) * 1e12;
  for (int i = 0; i < alpha.size(); ++i) {
    if (abs(beta(i)) <= S(1e-14) * abs(alpha(i))) continue;  // an infinite eigenvalue
    const std::complex<S> vs = alpha(i) / beta(i);
    const C v(static_cast<double>(vs.real()), static_cast<double>(vs.imag()));
    if (!(std::abs(v) < big * 1e6) || !std::isfinite(v.real())) continue;
    z.push_back(v);
  }
  // Conjugate pairs made exact, near-real roots real.
  for (auto& v : z)
    if (std::abs(v.imag()) <= 1e-13 * std::abs(v)) v.imag(0.0);
  std::vector<bool> used(z.size(), false);
  for (std::size_t i = 0; i < z.size(); ++i) {
    if (used[i] || z[i].imag() <= 0.0) continue;
    std::size_t best = z.size();
    double d = kInf;
    for (std::size_t j = 0; j < z.size(); ++j)
      if (!used[j] && z[j].imag() < 0.0 && std::abs(z[j] - std::conj(z[i])) < d) d = std::abs(z[j] - std::conj(z[i])), best = j;
    if (best == z.size()) continue;
    const C m(0.5 * (z[i].real() + z[best].real()), 0.5 * (z[i].imag() - z[best].imag()));
    z[i] = m;
    z[best] = std::conj(m);
    used[i] = used[best] = true;
  }
  return z;
}

}  // namespace

std::vector<C> invariant_zeros(const StateSpaceModel& s) { return zeros_of(cast_ss<double>(s)); }

namespace {

template <class S>
C evaluate_of(const Ss<S>& s, C lambda) {
  using CS = std::complex<S>;
  const int n = s.order();
  if (n == 0) return static_cast<double>(s.D);
  const CS l(static_cast<S>(lambda.real()), static_cast<S>(lambda.imag()));
  const Mat<CS> M = l * Mat<CS>::Identity(n, n) - s.A.template cast<CS>();
  const Vec<CS> x = dense::lu_solve(M, Vec<CS>(s.B.template cast<CS>()));
  CS y = s.D;
  for (int i = 0; i < n; ++i) y += s.C(i) * x(i);
  return {static_cast<double>(y.real()), static_cast<double>(y.imag())};
}

template <class S>
Zpk zpk_from(const Ss<S>& s, std::vector<C> poles, double T) {
  Zpk l;
  l.sample_time_s = T;
  l.poles = std::move(poles);
  l.zeros = zeros_of(s);
  // The gain at a point of the axis away from every root: the geometric mean of their moduli.
  double sum = 0.0;
  int cnt = 0;
  for (const auto* v : {&l.poles, &l.zeros})
    for (const C& r : *v)
      if (r != 0.0) sum += std::log(std::abs(r)), ++cnt;
  const double y0 = (cnt ? std::exp(sum / cnt) : 1.0) * 1.2345;
  const C lambda(0.0, y0);
  const C h = evaluate_of(s, lambda);
  C lg = std::log(h);
  for (const C& z : l.zeros) lg -= std::log(lambda - z);
  for (const C& p : l.poles) lg += std::log(lambda - p);
  const C k = std::exp(C(0.0, lg.imag()));
  l.log_gain = lg.real();
  l.negative = k.real() < 0.0;
  if (h == 0.0) l.log_gain = -kInf;
  return l;
}

}  // namespace

std::complex<double> evaluate(const StateSpaceModel& s, C lambda) { return evaluate_of(cast_ss<double>(s), lambda); }

Zpk zpk_of(const StateSpaceModel& s, std::vector<C> poles, double T) { return zpk_from(cast_ss<double>(s), std::move(poles), T); }

Zpk parallel(const Zpk& a, const Zpk& b) {
  assert(a.sample_time_s == b.sample_time_s && a.delay_s == 0.0 && b.delay_s == 0.0);
  if (a.is_zero()) return b;
  if (b.is_zero()) return a;
  const StateSpaceModel sa = realize(a), sb = realize(b);
  const int na = sa.order(), nb = sb.order();
  StateSpaceModel s;
  s.A = MatrixXd::Zero(na + nb, na + nb);
  s.A.topLeftCorner(na, na) = sa.A;
  s.A.bottomRightCorner(nb, nb) = sb.A;
  s.B = VectorXd(na + nb);
  s.B << sa.B, sb.B;
  s.C = Eigen::RowVectorXd(na + nb);
  s.C << sa.C, sb.C;
  s.D = sa.D + sb.D;
  std::vector<C> poles = a.poles;
  poles.insert(poles.end(), b.poles.begin(), b.poles.end());
  return zpk_of(s, poles, a.sample_time_s);
}

Zpk sampled_plant(const Zpk& p, double T, double delay) {
  // An unstable mode that grows by e^{pT} per sample maps to lambda = (2/T)(1 - 2e^{-pT}), which
  // the w-plane tells from the hold's zero at 2/T with about e^{pT} eps of relative error: beyond
  // Re(p) T = 12 (growth 1.6e5 per sample, no loop can catch it) the figures would lose their
  // 1e-7, and the sampled loop is refused.
  for (const C& c : p.poles)
    if (c.real() * T > 12.0)
      throw NumericalError(fmt::format(
          "the plant's unstable pole at {:.6g}{:+.6g}j rad/s grows by a factor e^{:.3g} per sample at {:.6g} Hz: "
          "the sampled loop cannot be resolved (sample faster than {:.3g} Hz)",
          c.real(), c.imag(), c.real() * T, 1.0 / T, c.real() / 12.0));
  using LD = long double;
  Zpk delay_free = p;
  delay_free.delay_s = 0.0;
  const StateSpaceModel s = realize(delay_free);
  // The plant's own delay and the one given, split into whole samples q and a fraction r of
  // one. Only the fraction goes through the state space (the modified z-transform: one held
  // command more); each whole sample is z^-1 = (1 - lambda T/2) / (1 + lambda T/2) in the
  // w-plane, a zero at 2/T and a pole at -2/T put in exactly. (Through the state space, q
  // delay states are a q-fold zero at 2/T that an eigenvalue solver finds eps^(1/q) off.)
  const double total = delay + p.delay_s;
  const double q_real = std::floor(total / T + 1e-12);
  const double r = std::max(0.0, total - q_real * T);
  const Dm<LD> d = zoh_of(cast_ss<LD>(s), T, r < 1e-12 * T ? 0.0 : r);
  const Ss<LD> w = w_plane_of(d, T);
  std::vector<C> poles;
  for (const C& c : p.poles) poles.push_back(c == 0.0 ? C(0.0) : (2.0 / T) * std::tanh(0.5 * T * c));
  for (int i = s.order(); i < d.order(); ++i) poles.emplace_back(-2.0 / T, 0.0);  // z = 0: a held command
  Zpk l = zpk_from(w, poles, T);
  const auto q = static_cast<std::size_t>(q_real);
  l.zeros.insert(l.zeros.end(), q, C(2.0 / T, 0.0));
  l.poles.insert(l.poles.end(), q, C(-2.0 / T, 0.0));
  if (q % 2 == 1) l.negative = !l.negative;  // (1 - lambda T/2) = -(T/2)(lambda - 2/T): k = -1 a sample
  // Snap roots onto the axis as zpk() does for continuous ones.
  for (auto* v : {&l.zeros, &l.poles})
    for (C& r : *v) {
      if (std::abs(r.real()) <= kAxisTolerance * std::abs(r)) r.real(0.0);
      if (std::abs(r.imag()) <= kAxisTolerance * std::abs(r)) r.imag(0.0);
    }
  return l;
}

bool closed_loop_poles(const Zpk& loop, std::vector<C>* poles) {
  const StateSpaceModel s = realize(loop);
  const double den = 1.0 + s.D;
  if (!(std::abs(den) > 1e-14 * std::max(1.0, std::abs(s.D)))) return false;
  const MatrixXd Acl = s.A - s.B * s.C / den;
  *poles = eigenvalues(Acl);
  return true;
}

}  // namespace loopsmith::lti
