#include "loopsmith/model/discrete_compensator.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>
#include <fmt/format.h>

#include "detail/nlopt_problem.hpp"
#include "loopsmith/error.hpp"
#include "loopsmith/runtime/hardware.hpp"
#include "loopsmith/lti/discretize.hpp"
#include "loopsmith/lti/state_space.hpp"

namespace loopsmith::model {

using C = std::complex<double>;

const char* to_string(Discretization d) {
  switch (d) {
    case Discretization::kTustin: return "tustin";
    case Discretization::kMatched: return "matched";
    case Discretization::kZoh: return "zoh";
    case Discretization::kFit: return "fit";
  }
  return "?";
}

Discretization discretization_from_string(const std::string& s) {
  if (s == "tustin") return Discretization::kTustin;
  if (s == "matched") return Discretization::kMatched;
  if (s == "zoh") return Discretization::kZoh;
  if (s == "fit") return Discretization::kFit;
  throw UsageError("discretization `" + s + "`: use tustin, matched, zoh or fit");
}

void split_integral(const model::Compensator& c, lti::TransferFunction* lead_lag, double* ki) {
  if (c.form == model::Compensator::Form::kPaper) {
    *lead_lag = lti::TransferFunction::from_compensator_form(c.gain, c.zeros_rad_s, c.poles_rad_s, 0.0);
    *ki = c.ki;
    return;
  }
  const lti::Polynomial& N = c.tf.num();
  const lti::Polynomial& D = c.tf.den();
  if (D.roots_at_origin() != 1 || N.roots_at_origin() > 0) {
    *lead_lag = c.tf;
    *ki = 0.0;
    return;
  }
  // Gc = r/s + (N - r D1) / (s D1), D = s D1, r = N(0)/D1(0); N - r D1 vanishes at 0 exactly.
  const lti::Polynomial D1 = D.deflate_origin(1);
  const double r = N[0] / D1[0];
  std::vector<double> rest = (N - r * D1).ascending();
  if (rest.empty()) rest = {0.0};
  rest[0] = 0.0;
  lti::Polynomial num = lti::Polynomial::from_ascending(rest);
  num = num.is_zero() ? num : num.deflate_origin(1);
  *lead_lag = lti::TransferFunction(num.is_zero() ? lti::Polynomial::constant(0.0) : num, D1);
  *ki = r;
}

namespace {

// Pairs roots into at most-quadratic factors: conjugate pairs together, real roots two by two
// (sorted, so that neighbours share a section).
std::vector<std::vector<C>> pair_roots(std::vector<C> roots) {
  std::vector<std::vector<C>> groups;
  std::vector<C> reals;
  std::sort(roots.begin(), roots.end(), [](C a, C b) { return a.real() != b.real() ? a.real() < b.real() : a.imag() < b.imag(); });
  std::vector<bool> used(roots.size(), false);
  for (std::size_t i = 0; i < roots.size(); ++i) {
    if (used[i]) continue;
    if (std::abs(roots[i].imag()) > 1e-12 * std::max(1.0, std::abs(roots[i]))) {
      // find its conjugate
      std::size_t best = i;
      double d = 1e300;
      for (std::size_t j = 0; j < roots.size(); ++j)
        if (!used[j] && j != i && std::abs(roots[j] - std::conj(roots[i])) < d) {
          d = std::abs(roots[j] - std::conj(roots[i]));
          best = j;
        }
      used[i] = used[best] = true;
      groups.push_back({roots[i], std::conj(roots[i])});
    } else {
      used[i] = true;
      reals.push_back({roots[i].real(), 0.0});
    }
  }
  for (std::size_t i = 0; i < reals.size(); i += 2) {
    if (i + 1 < reals.size())
      groups.push_back({reals[i], reals[i + 1]});
    else
      groups.push_back({reals[i]});
  }
  return groups;
}

// (1 - r1 q)(1 - r2 q) in q = 1/z: {1, -(r1 + r2), r1 r2}
std::array<double, 3> factor_coeffs(const std::vector<C>& g) {
  if (g.empty()) return {1.0, 0.0, 0.0};
  if (g.size() == 1) return {1.0, -g[0].real(), 0.0};
  return {1.0, -(g[0] + g[1]).real(), (g[0] * g[1]).real()};
}

std::vector<runtime::BiquadCoefficients> sections_from(const std::vector<C>& zeros, const std::vector<C>& poles,
                                                       double gain, int delay) {
  auto zg = pair_roots(zeros);
  auto pg = pair_roots(poles);
  const std::size_t n = std::max({zg.size(), pg.size(), std::size_t{1}});
  zg.resize(n);
  pg.resize(n);
  std::vector<runtime::BiquadCoefficients> s;
  for (std::size_t i = 0; i < n; ++i) {
    auto b = factor_coeffs(zg[i]);
    const auto a = factor_coeffs(pg[i]);
    if (i == 0) {
      for (double& x : b) x *= gain;
      // A pure delay of `delay` samples (relative degree in z) goes into the first section.
      for (int d = 0; d < delay; ++d) {
        b = {0.0, b[0], b[1]};
      }
    }
    s.push_back({b[0], b[1], b[2], a[1], a[2]});
  }
  return s;
}

C eval_sections(const std::vector<runtime::BiquadCoefficients>& s, C z) {
  const C q = 1.0 / z;
  C h = 1.0;
  for (const auto& c : s) h *= (c.b0 + c.b1 * q + c.b2 * q * q) / (1.0 + c.a1 * q + c.a2 * q * q);
  return h;
}

// The largest error up to a fifth of the Nyquist frequency, in units of the tolerances (0.1 dB,
// 1 deg): what the fit minimizes.
// p = 0: the largest; p > 0: the p-norm (smooth, for the search).
template <class Response>
double scaled_error(const model::Compensator& c, const Response& hd, double w_max, int p = 0) {
  double e = 0.0, sum = 0.0;
  int n = 0;
  for (const double w : lti::log_grid(1e-2, w_max, 200)) {
    const C q = hd(w) / c.tf.at(w);
    const double g = std::abs(20.0 * std::log10(std::abs(q))) / 0.1, ph = std::abs(std::arg(q)) * 180.0 / std::numbers::pi;
    e = std::max({e, g, ph});
    if (p > 0) sum += std::pow(g, p) + std::pow(ph, p), n += 2;
  }
  return p > 0 ? std::pow(sum / n, 1.0 / p) : e;
}

}  // namespace

// Frequency-response fit: from the matched map, the discrete roots whose s-plane value is not
// negligible against the sample rate (|s| T > 1e-3) are moved, z = exp(s e^d T) for a real
// root (its magnitude scaled by e^d), and every excess zero slides along (-1, 1), to minimize
// the largest of |dB error| / 0.1 and |deg error| / 1 up to Nyquist / 5 (NLopt's Subplex,
// derivative-free, from a deterministic start). The DC gain stays matched. Roots far below the
// sample rate (the 0.06 rad/s lag at z = 0.9995) keep their exact matched place.
template <class Build>
void refine_fit(const model::Compensator& c, const std::vector<C>& zs, const std::vector<C>& ps, double T,
                DiscreteCompensator& d, const Build& build) {
  const double w_max = 0.2 * std::numbers::pi / T;
  struct Free {
    bool pole;
    std::size_t index;
  };
  std::vector<Free> free;
  for (std::size_t i = 0; i < zs.size(); ++i)
    if (std::abs(zs[i]) * T > 1e-3) free.push_back({false, i});
  for (std::size_t i = 0; i < ps.size(); ++i)
    if (std::abs(ps[i]) * T > 1e-3) free.push_back({true, i});
  const std::size_t excess = ps.size() > zs.size() ? ps.size() - zs.size() : 0;
  // Plus one corrector, a real zero and pole (1 - r/z)/(1 - q/z) starting as 1: with it the
  // gain and the phase errors can be traded apart inside the band (Bode's relation binds them
  // over all frequencies, not over a fifth of them).
  const std::size_t n = free.size() + excess + 2;
  if (free.size() + excess == 0) return;
  auto roots_of = [&](const std::vector<double>& x, std::vector<C>& zd, std::vector<C>& pd) {
    zd.clear();
    pd.clear();
    for (const C& s : zs) zd.push_back(std::exp(s * T));
    for (const C& s : ps) pd.push_back(std::exp(s * T));
    for (std::size_t k = 0; k < free.size(); ++k) {
      const auto& f = free[k];
      const C s = (f.pole ? ps[f.index] : zs[f.index]) * std::exp(x[k]);
      (f.pole ? pd : zd)[f.index] = std::exp(s * T);
    }
    for (std::size_t k = 0; k < excess; ++k) zd.push_back(0.999 * std::tanh(x[free.size() + k]));
    const double r = 0.999 * std::tanh(x[n - 2]), q = 0.999 * std::tanh(x[n - 1]);
    if (r != q) {
      zd.push_back(r);
      pd.push_back(q);
    }
  };
  auto response = [&](const std::vector<runtime::BiquadCoefficients>& sec) {
    DiscreteCompensator t = d;
    t.sections = sec;
    return [t](double w) { return t.at(w); };
  };
  auto objective = [&](const std::vector<double>& x) {
    std::vector<C> zd, pd;
    roots_of(x, zd, pd);
    // Conjugate pairs must stay pairs: every free root here is real or scaled with its partner.
    return scaled_error(c, response(build(zd, pd)), w_max, 16);
  };
  std::vector<double> x(n, 0.0);
  for (std::size_t k = 0; k < excess; ++k) x[free.size() + k] = std::atanh(-0.99 / 0.999);
  detail::NloptProblem o(nlopt::LN_SBPLX, static_cast<unsigned>(n));
  std::vector<double> lo(n, -1.0), hi(n, 1.0);
  for (std::size_t k = free.size(); k < n; ++k) lo[k] = -5.0, hi[k] = 5.0;
  o.opt().set_lower_bounds(lo);
  o.opt().set_upper_bounds(hi);
  o.set_objective([&](const double* v) { return objective(std::vector<double>(v, v + n)); });
  o.opt().set_xtol_rel(1e-10);
  o.opt().set_maxeval(1500);
  // A few deterministic starts of the corrector; the best by the largest error wins.
  double best_max = scaled_error(c, response(d.sections), w_max);
  std::vector<double> best_x;
  for (const auto& [r0, q0] : {std::pair{0.0, 0.0}, {0.5, 0.3}, {-0.5, -0.3}, {0.3, 0.5}, {-0.3, -0.5}}) {
    std::vector<double> xs = x;
    xs[n - 2] = std::atanh(r0 / 0.999);
    xs[n - 1] = std::atanh(q0 / 0.999);
    double f = 0.0;
    if (o.minimize(xs, f) < 0) continue;  // a start that ends in failure or round-off is dropped
    std::vector<C> zd, pd;
    roots_of(xs, zd, pd);
    const double m = scaled_error(c, response(build(zd, pd)), w_max);
    if (m < best_max) best_max = m, best_x = xs;
  }
  if (best_x.empty()) return;  // the matched map stays
  std::vector<C> zd, pd;
  roots_of(best_x, zd, pd);
  d.sections = build(zd, pd);
}

C DiscreteCompensator::at_z(C z) const {
  C h = eval_sections(sections, z);
  if (ki != 0.0) {
    const double T = sample_time_s;
    h += integral_rule == runtime::IntegralRule::kTrapezoidal ? ki * T * 0.5 * (z + 1.0) / (z - 1.0)
                                                               : ki * T / (z - 1.0);
  }
  return h;
}

DiscreteCompensator discretize(const model::Compensator& c, double T, const DiscretizeOptions& opt_in) {
  assert(T > 0.0);
  DiscretizeOptions opt = opt_in;
  if (opt.method == Discretization::kTustin && opt.auto_prewarp) {
    // Golden-section search of the prewarping frequency over (0, 0.9 Nyquist), on the largest
    // gain error up to Nyquist / 5 (a unimodal function of w_p in practice; the plain Tustin
    // map, w_p -> 0, is kept if it is better).
    const double nyq = std::numbers::pi / T;
    auto err = [&](double wp) {
      DiscretizeOptions o{Discretization::kTustin, wp, false};
      return discretization_error(c, discretize(c, T, o), 1e-3, 0.2 * nyq).max_gain_db;
    };
    double a = 1e-3 * nyq, b = 0.9 * nyq;
    for (int i = 0; i < 40; ++i) {
      const double m1 = a + 0.381966 * (b - a), m2 = a + 0.618034 * (b - a);
      if (err(m1) < err(m2)) b = m2; else a = m1;
    }
    const double wp = 0.5 * (a + b);
    opt.prewarp_rad_s = err(wp) < err(0.0) ? wp : 0.0;
    opt.auto_prewarp = false;
  }
  lti::TransferFunction ll;
  DiscreteCompensator d;
  d.sample_time_s = T;
  d.method = opt.method;
  d.prewarp_rad_s = opt.method == Discretization::kTustin ? opt.prewarp_rad_s : 0.0;
  split_integral(c, &ll, &d.ki);
  d.integral_rule = opt.method == Discretization::kZoh ? runtime::IntegralRule::kForwardEuler
                                                       : runtime::IntegralRule::kTrapezoidal;
  if (ll.num().is_zero()) {
    d.sections = {{0.0, 0.0, 0.0, 0.0, 0.0}};
    return d;
  }
  const auto zs = ll.zeros();
  const auto ps = ll.poles();
  std::vector<C> zd, pd;
  int delay = 0;
  double dc_target = 0.0;  // matched and Tustin: the discrete DC gain equals the continuous one
  switch (opt.method) {
    case Discretization::kTustin: {
      const double cc = d.prewarp_rad_s > 0.0 ? d.prewarp_rad_s / std::tan(0.5 * d.prewarp_rad_s * T) : 2.0 / T;
      for (const C& s : zs) zd.push_back((cc + s) / (cc - s));
      for (const C& s : ps) pd.push_back((cc + s) / (cc - s));
      for (std::size_t k = zs.size(); k < ps.size(); ++k) zd.push_back(-1.0);
      break;
    }
    case Discretization::kMatched: {
      for (const C& s : zs) zd.push_back(std::exp(s * T));
      for (const C& s : ps) pd.push_back(std::exp(s * T));
      for (std::size_t k = zs.size(); k < ps.size(); ++k) zd.push_back(-1.0);
      break;
    }
    case Discretization::kFit:  // starts from the matched map; refined below
    case Discretization::kZoh: {
      if (opt.method == Discretization::kFit) {
        for (const C& s : zs) zd.push_back(std::exp(s * T));
        for (const C& s : ps) pd.push_back(std::exp(s * T));
        for (std::size_t k = zs.size(); k < ps.size(); ++k) zd.push_back(-1.0);
        break;
      }
      const auto h = lti::zoh_zeros(ll, T);
      for (const C& z : h.zeros) zd.push_back(z);
      for (const C& s : ps) pd.push_back(std::exp(s * T));
      delay = h.relative_degree;
      break;
    }
  }
  // Gain: match the continuous lead-lag part at DC (it has no pole at s = 0).
  dc_target = ll.dc_gain();
  auto build = [&](const std::vector<C>& z, const std::vector<C>& p) {
    auto sec = sections_from(z, p, 1.0, delay);
    const C h1 = eval_sections(sec, 1.0);
    const double g = dc_target / h1.real();
    for (auto& x : {&sec[0].b0, &sec[0].b1, &sec[0].b2}) *x *= g;
    return sec;
  };
  d.sections = build(zd, pd);
  if (opt.method == Discretization::kFit) refine_fit(c, zs, ps, T, d, build);
  return d;
}

namespace {

// a + b + c with the rounding of the first sum recovered (Knuth's TwoSum): the sums 1 + a1 + a2
// and b0 + b1 + b2 of a section near z = 1 are small differences of numbers near 1.
double sum3(double a, double b, double c) {
  const double s = a + b;
  const double bb = s - a;
  const double err = (a - (s - bb)) + (b - bb);
  return s + (c + err);
}

// The roots u of alpha u^2 + beta u + gamma (the stable quadratic formula).
std::vector<C> quadratic_roots(double alpha, double beta, double gamma) {
  if (alpha == 0.0) return beta == 0.0 ? std::vector<C>{} : std::vector<C>{C(-gamma / beta, 0.0)};
  const double disc = std::fma(beta, beta, -4.0 * alpha * gamma);
  if (disc >= 0.0) {
    const double q = -0.5 * (beta + std::copysign(std::sqrt(disc), beta));
    if (q == 0.0) return {C(0.0), C(0.0)};
    return {C(q / alpha, 0.0), C(gamma / q, 0.0)};
  }
  const double re = -beta / (2.0 * alpha), im = std::sqrt(-disc) / (2.0 * std::abs(alpha));
  return {C(re, im), C(re, -im)};
}

// One z-polynomial's roots, as u = z - 1, mapped to the scaled w-plane: lambda = (2/T) u/(2 + u)
// with z - z_i = (T/2)(2 + u_i)(lambda - lambda_i) / (1 - lambda T/2); a root at z = -1 is at
// lambda = infinity and gives z + 1 = 2 / (1 - lambda T/2). Adds the finite roots to `roots`
// and ln|constant| to log_k (its sign to neg); returns the polynomial's degree in z.
int map_roots(double alpha, double beta, double gamma, double T, std::vector<C>& roots, double& log_k, bool& neg) {
  int degree = 0;
  for (const C& u : quadratic_roots(alpha, beta, gamma)) {
    ++degree;
    const C two_u = 2.0 + u;
    if (std::abs(two_u) <= 1e-12) {
      log_k += std::log(2.0);
      continue;
    }
    roots.push_back(2.0 / T * u / two_u);
    const C f = 0.5 * T * two_u;
    log_k += std::log(std::abs(f));
    if (u.imag() == 0.0 && f.real() < 0.0) neg = !neg;
  }
  return degree;
}

}  // namespace

lti::Zpk to_w_plane(const DiscreteCompensator& d) {
  const double T = d.sample_time_s;
  lti::Zpk l = lti::zpk_gain(1.0, T);
  for (const auto& s : d.sections) {
    // num: b0 z^2 + b1 z + b2 -> in u: b0 u^2 + (2 b0 + b1) u + (b0 + b1 + b2); den likewise, monic.
    const double lead = s.b0 != 0.0 ? s.b0 : s.b1 != 0.0 ? s.b1 : s.b2;
    if (lead == 0.0) return lti::zpk_gain(0.0, T);
    double log_k = std::log(std::abs(lead));
    bool neg = lead < 0.0;
    std::vector<C> zs, ps;
    const int m = s.b0 != 0.0 ? map_roots(s.b0, 2.0 * s.b0 + s.b1, sum3(s.b0, s.b1, s.b2), T, zs, log_k, neg)
                  : s.b1 != 0.0 ? map_roots(0.0, s.b1, s.b1 + s.b2, T, zs, log_k, neg)
                                : 0;
    double den_log = 0.0;
    bool den_neg = false;
    map_roots(1.0, 2.0 + s.a1, sum3(1.0, s.a1, s.a2), T, ps, den_log, den_neg);
    log_k -= den_log;
    neg = neg != den_neg;
    // (1 - lambda T/2)^(2 - m) = (-T/2)^(2 - m) (lambda - 2/T)^(2 - m): the section's delays.
    for (int e = 0; e < 2 - m; ++e) {
      zs.emplace_back(2.0 / T, 0.0);
      log_k += std::log(0.5 * T);
      neg = !neg;
    }
    lti::Zpk sec;
    sec.zeros = std::move(zs);
    sec.poles = std::move(ps);
    sec.log_gain = log_k;
    sec.negative = neg;
    sec.sample_time_s = T;
    l = lti::series(l, sec);
  }
  if (d.ki != 0.0) {
    // Trapezoidal: ki T/2 (z + 1)/(z - 1) = ki / lambda; forward Euler: ki T / (z - 1) =
    // ki (1 - lambda T/2) / lambda.
    lti::Zpk in = lti::zpk_gain(d.ki, T);
    in.poles = {C(0.0)};
    if (d.integral_rule == runtime::IntegralRule::kForwardEuler) {
      in.zeros = {C(2.0 / T, 0.0)};
      in.log_gain += std::log(0.5 * T);
      in.negative = !in.negative;
    }
    l = lti::parallel(l, in);
  }
  return l;
}

bool runs_at(const DiscreteCompensator& d, double rate_hz) {
  return rate_hz > 0.0 && std::abs(d.sample_time_s * rate_hz - 1.0) <= 1e-12;
}

runtime::ServoCompConfig to_servo_config(const DiscreteCompensator& d, double output_limit_counts,
                                         double integral_limit_counts, double integral_sign_change_factor) {
  runtime::ServoCompConfig c;
  c.sample_time_s = d.sample_time_s;
  if (d.sections.size() > runtime::kMaxSections)
    throw Error("the compensator needs " + std::to_string(d.sections.size()) + " sections; the runtime runs at most " +
                std::to_string(runtime::kMaxSections));
  for (std::size_t i = 0; i < d.sections.size(); ++i) c.sections[i] = d.sections[i];
  c.n_sections = d.sections.size();
  c.ki = d.ki;
  c.integral_rule = d.integral_rule;
  c.output_limit_counts = output_limit_counts;
  c.integral_limit_counts = integral_limit_counts;
  c.integral_sign_change_factor = integral_sign_change_factor;
  return c;
}

DiscretizationError discretization_error(const model::Compensator& c, const DiscreteCompensator& d, double w_min,
                                         double w_max) {
  DiscretizationError e;
  e.w_max_rad_s = w_max;
  for (double w : lti::log_grid(w_min, w_max, 2000)) {
    const C hc = c.tf.at(w);
    const C hd = d.at(w);
    const double db = 20.0 * std::log10(std::abs(hd) / std::abs(hc));
    e.max_gain_db = std::max(e.max_gain_db, std::abs(db));
    if (db > e.max_gain_excess_db) e.max_gain_excess_db = db;
    e.max_phase_deg = std::max(e.max_phase_deg, std::abs(std::arg(hd / hc)) * 180.0 / std::numbers::pi);
  }
  return e;
}

void ServoRules::validate(const std::string& what) const {
  if (!(integral_sign_change_factor >= 0.0 && integral_sign_change_factor <= 1.0))
    throw UsageError(fmt::format("`{}`: integral_sign_change_factor {} must be in [0, 1]", what, integral_sign_change_factor));
  if (!(integral_limit > 0.0) || !(output_limit > 0.0))
    throw UsageError(fmt::format("`{}`: the integral and output limits must be positive", what));
  if (dac_bits != 0 && (dac_bits < runtime::kDacBitsMin || dac_bits > runtime::kDacBitsMax))
    throw UsageError(fmt::format("`{}`: dac_bits {} must be {} to {} (0: no DAC)", what, dac_bits, runtime::kDacBitsMin,
                                 runtime::kDacBitsMax));
  if (!(counts_per_unit > 0.0 && std::isfinite(counts_per_unit)))
    throw UsageError(fmt::format("`{}`: counts_per_unit {} must be positive", what, counts_per_unit));
}

}  // namespace loopsmith::model
