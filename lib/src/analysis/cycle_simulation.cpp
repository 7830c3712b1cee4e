#include "loopsmith/analysis/cycle_simulation.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <fmt/format.h>

#include "loopsmith/error.hpp"
#include "loopsmith/model/discrete_compensator.hpp"
#include "loopsmith/lti/discretize.hpp"
#include "loopsmith/lti/state_space.hpp"
#include "detail/dense.hpp"

namespace loopsmith::analysis {

namespace dense = ::loopsmith::detail::dense;

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using C = std::complex<double>;

// The sampled closed loop as a map on a state vector: [plant (n), sections (2 each),
// integral, previous error, element output y], the element's branch and input alongside.
class Loop {
 public:
  // delay: the plant's input delay (its delay_s and the loop's), whole samples and a fraction
  // as delay states after the plant's own (lti::zoh).
  Loop(model::DiscreteCompensator disc, const lti::TransferFunction& plant, const model::Nonlinearity& el, double T,
       double delay)
      : el_(el), T_(T), delay_(delay), disc_(std::move(disc)), pss_(lti::zoh_state_space(plant, T, delay)) {
    n_ = static_cast<int>(pss_.Phi.rows());
    ns_ = static_cast<int>(disc_.sections.size());
  }
  int dim() const { return n_ + 2 * ns_ + 3; }
  int plant_dim() const { return n_; }

  struct State {
    VectorXd v;
    model::ElementState el;
  };

  double x_of(const State& s) const { return (pss_.C * s.v.head(n_))(0); }

  // What the loop reads of the joint: the joint itself, or the rig's measurement of it.
  void measure_with(double noise_rad, double quantum_rad, std::uint64_t seed) {
    noise_ = noise_rad;
    quantum_ = quantum_rad;
    rng_.seed(seed);
  }

  // One sample: measure y, compute u, advance the plant to the next sample, then move the
  // element along the plant's output.
  void step(State& s) const {
    double y = s.el.y;
    if (noise_ > 0.0) y += noise_ * gauss_(rng_);
    if (quantum_ > 0.0) y = quantum_ * std::round(y / quantum_);
    const double e = -y;
    double u = e;
    int k = n_;
    for (const auto& c : disc_.sections) {  // transposed direct form II, state in v
      const double out = c.b0 * u + s.v(k);
      s.v(k) = c.b1 * u - c.a1 * out + s.v(k + 1);
      s.v(k + 1) = c.b2 * u - c.a2 * out;
      u = out;
      k += 2;
    }
    double& integ = s.v(k);
    double& e_prev = s.v(k + 1);
    if (disc_.ki != 0.0) integ += disc_.ki * T_ * 0.5 * (e + e_prev);
    e_prev = e;
    u += integ;
    s.v.head(n_) = pss_.Phi * s.v.head(n_) + pss_.Gamma * u;
    s.el = el_.step(s.el, x_of(s));
    s.v(k + 2) = s.el.y;
  }

  // The state on the predicted cycle at the phase where x crosses zero going up: the plant at
  // its sinusoidal steady state for the cycle's command, the integral at its phasor, the
  // element on its periodic branch.
  State on_cycle(const LimitCycle& p, const lti::TransferFunction& plant, const model::Compensator& comp) const {
    State s;
    s.v = VectorXd::Zero(dim());
    const double A = p.amplitude_rad, w = p.w_rad_s;
    const C N = model::describing_function(el_, A);
    const C E = -N * A;                   // error phasor (x = Im(A e^{jwt}))
    const C U = comp.tf.at(w) * E;        // command phasor
    // Plant state phasor (jw I - A)^-1 B U in the realization the discrete plant was made from.
    // With a delay the plant sees the command delay late, and the delay states hold the
    // commands of the past samples, u[k-1] .. u[k-m].
    const auto ss = lti::realize(lti::zpk(plant));
    const int np = static_cast<int>(ss.A.rows());
    const C sw(0.0, w);
    const Eigen::VectorXcd X =
        dense::lu_solve(Eigen::MatrixXcd(sw * Eigen::MatrixXcd::Identity(np, np) - ss.A.cast<C>()),
                        Eigen::VectorXcd(ss.B.cast<C>() * (U * std::polar(1.0, -w * delay_))));
    for (int i = 0; i < np; ++i) s.v(i) = X(i).imag();
    for (int i = np; i < n_; ++i) s.v(i) = (U * std::polar(1.0, -w * T_ * (i - np + 1))).imag();
    lti::TransferFunction ll;
    double ki = 0.0;
    model::split_integral(comp, &ll, &ki);
    const int k = n_ + 2 * ns_;
    if (ki != 0.0) s.v(k) = (ki / sw * E).imag();
    s.v(k + 1) = E.imag();
    // Element: its periodic state at theta = 0 (x = 0, rising).
    model::ElementState es = el_.rest(-A);
    for (int pass = 0; pass < 2; ++pass)
      for (int i = 1; i <= 2048; ++i) {
        const double th = -std::numbers::pi / 2 + 2 * std::numbers::pi * i / 2048;
        if (pass == 1 && th > 0.0) break;
        es = el_.step(es, A * std::sin(th));
      }
    es = el_.step(es, x_of(s));
    s.el = es;
    s.v(k + 2) = es.y;
    return s;
  }

  const model::Nonlinearity& element() const { return el_; }

 private:
  const model::Nonlinearity& el_;
  double T_;
  double delay_;
  double noise_ = 0.0, quantum_ = 0.0;
  mutable std::mt19937_64 rng_;
  mutable std::normal_distribution<double> gauss_;
  model::DiscreteCompensator disc_;
  lti::DiscreteStateSpace pss_;
  int n_ = 0, ns_ = 0;
};

struct Measured {
  bool oscillating = false;
  double ax = 0, ay = 0, w = 0;
  double period_samples = 0;
};

Measured measure(const Loop& loop, Loop::State& s, long samples, double T, double threshold) {
  std::vector<double> xs, ys;
  xs.reserve(static_cast<std::size_t>(samples));
  ys.reserve(static_cast<std::size_t>(samples));
  for (long k = 0; k < samples; ++k) {
    loop.step(s);
    xs.push_back(loop.x_of(s));
    ys.push_back(s.el.y);
  }
  Measured m;
  const auto [xmin, xmax] = std::minmax_element(xs.begin(), xs.end());
  const auto [ymin, ymax] = std::minmax_element(ys.begin(), ys.end());
  m.ax = 0.5 * (*xmax - *xmin);
  m.ay = 0.5 * (*ymax - *ymin);
  const double mid = 0.5 * (*xmax + *xmin);
  std::vector<double> ups;
  for (std::size_t k = 1; k < xs.size(); ++k)
    if (xs[k - 1] < mid && xs[k] >= mid) ups.push_back(static_cast<double>(k - 1) + (mid - xs[k - 1]) / (xs[k] - xs[k - 1]));
  if (ups.size() >= 3 && m.ay > 1e-6 * std::max(threshold, 1e-12)) {
    m.period_samples = (ups.back() - ups.front()) / static_cast<double>(ups.size() - 1);
    m.w = 2.0 * std::numbers::pi / (m.period_samples * T);
    m.oscillating = true;
  }
  return m;
}

// The sections the simulated loop runs: the given ones (at the options' rate), or Tustin's.
model::DiscreteCompensator runs(const model::Compensator& comp, const CycleSimOptions& opt) {
  if (!opt.discrete) return model::discretize(comp, 1.0 / opt.sample_rate_hz, {});
  if (!model::runs_at(*opt.discrete, opt.sample_rate_hz))
    throw UsageError(fmt::format("`CycleSimOptions::sample_rate_hz` {:g} Hz is not the rate of the sections the loop runs "
                                 "({:g} Hz)",
                                 opt.sample_rate_hz, 1.0 / opt.discrete->sample_time_s));
  return *opt.discrete;
}

}  // namespace

ExactCycle simulate_cycle(const model::Compensator& comp, const lti::TransferFunction& plant, const model::Nonlinearity& el,
                          const LimitCycle& p, const CycleSimOptions& opt) {
  const double T = 1.0 / opt.sample_rate_hz;
  if (!(opt.noise_rad >= 0.0 && std::isfinite(opt.noise_rad)))
    throw UsageError(fmt::format("`CycleSimOptions::noise_rad` {} must be a finite angle >= 0", opt.noise_rad));
  if (opt.resolver_bits != 0 && (opt.resolver_bits < 2 || opt.resolver_bits > 24))
    throw UsageError(fmt::format("`CycleSimOptions::resolver_bits` {} must be 2 to 24 (0: no resolver)", opt.resolver_bits));
  Loop loop(runs(comp, opt), plant, el, T, opt.input_delay_s);
  const double quantum = opt.resolver_bits > 0 ? 2.0 * std::numbers::pi / std::ldexp(1.0, opt.resolver_bits) : 0.0;
  loop.measure_with(opt.noise_rad, quantum, opt.seed);
  Loop::State s = loop.on_cycle(p, plant, comp);
  const double period = 2.0 * std::numbers::pi / p.w_rad_s;
  const long settle = static_cast<long>(std::max(300.0, opt.settle_periods * period) / T);
  for (long k = 0; k < settle; ++k) loop.step(s);
  const long meas = static_cast<long>(opt.measure_periods * period / T);
  const Measured m = measure(loop, s, meas, T, el.threshold());
  ExactCycle r;
  if (!m.oscillating) {
    r.note = "the loop came to rest";
    return r;
  }
  r.found = true;
  r.amplitude_rad = m.ax;
  r.joint_amplitude_rad = m.ay;
  r.w_rad_s = m.w;
  r.period_samples = static_cast<int>(std::lround(m.period_samples));
  r.stable = true;  // it is what the loop settled into
  const double cycle = el.output_is_joint() ? m.ay : m.ax;
  if (quantum > 0.0 && cycle < quantum)
    r.note = fmt::format("the cycle ({:.4g} mrad) is under one resolver count ({:.4g} mrad): the quantizer dominates it",
                         cycle * 1e3, quantum * 1e3);
  return r;
}

ExactCycle exact_cycle(const model::Compensator& comp, const lti::TransferFunction& plant, const model::Nonlinearity& el,
                       const LimitCycle& p, const CycleSimOptions& opt) {
  const double T = 1.0 / opt.sample_rate_hz;
  const Loop loop(runs(comp, opt), plant, el, T, opt.input_delay_s);
  ExactCycle r;
  // Seed: the simulated orbit (for an unstable prediction the simulation drifts away; then the
  // predicted cycle itself is the seed).
  Loop::State s = loop.on_cycle(p, plant, comp);
  const double period = 2.0 * std::numbers::pi / p.w_rad_s;
  double period_samples = period / T;
  double seed_amplitude = 0.0;  // the simulated orbit's, when there is one
  if (p.stable) {
    const long settle = static_cast<long>(std::max(300.0, opt.settle_periods * period) / T);
    for (long k = 0; k < settle; ++k) loop.step(s);
    Loop::State probe = s;
    const Measured m = measure(loop, probe, static_cast<long>(opt.measure_periods * period / T), T, el.threshold());
    if (!m.oscillating) {
      r.note = "the loop came to rest: no orbit to refine";
      return r;
    }
    period_samples = m.period_samples;
    seed_amplitude = m.ax;
  }
  const double seed_scale = s.v.norm();
  // Align the seed with an upward crossing of x, where the element slides and the map is smooth.
  for (int k = 0; k < static_cast<int>(2 * period_samples) + 2; ++k) {
    const double x0 = loop.x_of(s);
    Loop::State n = s;
    loop.step(n);
    const double x1 = loop.x_of(n);
    s = n;
    if (x0 < 0.0 && x1 >= 0.0) break;
  }
  const int dim = loop.dim();
  auto flow = [&](const Loop::State& a, int N) {
    Loop::State b = a;
    for (int k = 0; k < N; ++k) loop.step(b);
    return b;
  };
  const int n0 = static_cast<int>(std::lround(period_samples));
  double best_res = 1e300;
  std::string rejected;  // why the last orbit that closed was not taken
  for (int dn : {0, 1, -1, 2, -2, 3, -3}) {
    const int N = n0 + dn;
    if (N < 4) continue;
    Loop::State x = s;
    double res = 1e300;
    MatrixXd M(dim, dim);
    double last = 1e300;
    int worse = 0;
    for (int it = 0; it < 12; ++it) {
      const Loop::State fx = flow(x, N);
      const VectorXd g = fx.v - x.v;
      res = g.norm() / std::max(1e-300, x.v.norm());
      if (res < 1e-11) break;
      // On a fixed pattern of events the map is affine and Newton closes in a step or two; a
      // residual that keeps growing means this N has no orbit here.
      if (res > last && ++worse >= 2) break;
      last = res;
      // Forward differences with a step far below the motion per sample, so that no event of
      // the element moves to another sample: the derivative of the map on its branch.
      for (int j = 0; j < dim; ++j) {
        Loop::State xp = x;
        const double h = 1e-8 * std::max(std::abs(x.v(j)), 1e-6 * p.amplitude_rad + 1e-12);
        xp.v(j) += h;
        if (j == dim - 1) xp.el.y = xp.v(j);
        M.col(j) = (flow(xp, N).v - fx.v) / h;
      }
      const VectorXd dx = dense::least_squares(M - MatrixXd::Identity(dim, dim), -g);
      if (!dx.allFinite()) break;
      x.v += dx;
      x.el.y = x.v(dim - 1);
    }
    best_res = std::min(best_res, res);
    // Closed in absolute terms too: against the seed's size, not the orbit's own (a Newton run
    // off to a huge state closes "relatively" on nothing).
    const double abs_res = (flow(x, N).v - x.v).norm() / std::max(1e-300, seed_scale);
    if (res < 1e-9 && !(abs_res < 1e-7)) {
      rejected = fmt::format("the orbit of {} samples closes only relative to its own size (residual {:.2g} of the "
                             "seed's)", N, abs_res);
      continue;
    }
    if (res < 1e-9) {
      // Converged: measure it, and its Floquet multipliers.
      Loop::State o = x;
      double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
      for (int k = 0; k < N; ++k) {
        loop.step(o);
        xmin = std::min(xmin, loop.x_of(o));
        xmax = std::max(xmax, loop.x_of(o));
        ymin = std::min(ymin, o.el.y);
        ymax = std::max(ymax, o.el.y);
      }
      // A true cycle of this loop: its amplitude within a factor of 5 of the describing
      // function's and of the simulation's, its frequency within a factor of 2 of the predicted.
      const double a = 0.5 * (xmax - xmin), w = 2.0 * std::numbers::pi / (N * T);
      auto off = [](double v, double ref, double f) { return !(v <= f * ref && v >= ref / f); };
      if (off(a, p.amplitude_rad, 5.0) || (seed_amplitude > 0.0 && off(a, seed_amplitude, 5.0)) ||
          off(w, p.w_rad_s, 2.0)) {
        rejected = fmt::format("the orbit that closes ({:.4g} rad at {:.4g} rad/s) is not this cycle: the describing "
                               "function gives {:.4g} rad at {:.4g} rad/s{}",
                               a, w, p.amplitude_rad, p.w_rad_s,
                               seed_amplitude > 0.0 ? fmt::format(", the simulation {:.4g} rad", seed_amplitude) : "");
        continue;
      }
      double mx = 0.0;
      for (const auto& m : lti::eigenvalues(M, false)) mx = std::max(mx, std::abs(m));
      r.found = true;
      r.amplitude_rad = 0.5 * (xmax - xmin);
      r.joint_amplitude_rad = 0.5 * (ymax - ymin);
      r.period_samples = N;
      r.w_rad_s = 2.0 * std::numbers::pi / (N * T);
      r.max_multiplier = mx;
      r.stable = mx < 1.0;
      return r;
    }
  }
  r.note = !rejected.empty() ? rejected
                              : "no orbit closes after a whole number of samples near the simulated period "
                                "(quasi-periodic); the simulated figures stand";
  (void)best_res;
  return r;
}

}  // namespace loopsmith::analysis
