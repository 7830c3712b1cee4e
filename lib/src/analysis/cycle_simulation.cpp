#include "loopsmith/analysis/cycle_simulation.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <fmt/format.h>

#include "loopsmith/error.hpp"
#include "loopsmith/model/discrete_compensator.hpp"
#include "loopsmith/lti/discretize.hpp"
#include "loopsmith/lti/state_space.hpp"
#include "loopsmith/lti/zpk.hpp"
#include "loopsmith/runtime/hardware.hpp"
#include "loopsmith/runtime/servo_comp.hpp"
#include "detail/dense.hpp"
#include "oscillation.hpp"

namespace loopsmith::analysis {

namespace dense = ::loopsmith::detail::dense;

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using C = std::complex<double>;

// The sampled closed loop as a map on a state vector: [plant (np), delayed commands (m), sections
// (2 each), integral, previous error, element output y], the element's branch alongside.
//
// Between samples the plant's output moves along its continuous path (the command held, and a
// fractional delay switching it within the period), which the element follows: each period in
// kSubsteps exact ZOH substeps, the path on each a cubic Hermite through the ends' values and
// slopes (error (w h)^4 / 384 of the motion: 2e-7 at 45 rad/s, 120 Hz, 4 substeps), cut at its turning
// points into monotone pieces that the element moves along (model::follow_hermite).
// So a slip stops where the actuator turns, not at the sample before it.
class Loop {
 public:
  // delay: the plant's input delay (its delay_s and the loop's), whole samples and a fraction,
  // in the state layout of lti::zoh (the delayed commands after the plant's own states).
  Loop(model::DiscreteCompensator disc, const lti::TransferFunction& plant, const model::Nonlinearity& el, double T,
       double delay, const std::optional<model::ServoRules>& servo)
      : el_(el), T_(T), delay_(delay), disc_(std::move(disc)), ss_(lti::realize(lti::zpk(plant))) {
    if (servo) rules_ = *servo;
    if (ss_.D != 0.0) throw UsageError("the cycle simulation needs a strictly proper plant (the joint cannot follow the valve "
                                       "command without lag)");
    np_ = ss_.order();
    if (np_ > lti::kMaxDegree) throw UsageError(fmt::format("the cycle simulation takes plants of degree up to {}", lti::kMaxDegree));
    ca_ = ss_.C * ss_.A;
    cb_ = ss_.C.dot(ss_.B);
    const double q_real = std::floor(delay / T + 1e-12);
    const int q = static_cast<int>(q_real);
    double r = delay - q_real * T;
    if (r < 1e-12 * T) r = 0.0;
    m_ = q + (r > 0.0 ? 1 : 0);
    n_ = np_ + m_;
    ns_ = static_cast<int>(disc_.sections.size());
    // The command reaching the plant: u[k-q-1] early in the period (a fractional delay), u[k-q] late.
    if (r > 0.0) segments_.push_back(segment(plant, r, np_ + q));
    segments_.push_back(segment(plant, T - r, q == 0 ? -1 : np_ + q - 1));
  }
  int dim() const { return n_ + 2 * ns_ + 3; }
  int y_index() const { return n_ + 2 * ns_ + 2; }

  struct State {
    VectorXd v;
    model::ElementState el;
    double read = 0.0;  ///< what the loop read of the joint at the last sample
  };

  double x_of(const State& s) const { return ss_.C.dot(s.v.head(np_)); }

  // What the loop reads of the joint: the joint itself, or the rig's measurement of it; and
  // whether the command leaves through the servo's DAC (a simulation: rounding has no derivative
  // for an exact orbit).
  void measure_with(double noise_rad, double quantum_rad, double reference_rad, std::uint64_t seed, bool dac) {
    noise_ = noise_rad;
    quantum_ = quantum_rad;
    reference_ = reference_rad;
    rng_.seed(seed);
    dac_ = dac && rules_.dac_bits > 0;
  }

  // One sample: measure y, compute u, move the plant and the element along the period's path.
  void step(State& s) const {
    const int k = n_ + 2 * ns_;
    double y = s.el.y;
    if (noise_ > 0.0) y += noise_ * gauss_(rng_);
    // The loop holds reference_ and reads the joint's position reference_ + y in whole counts.
    if (quantum_ > 0.0) y = quantum_ * std::round((reference_ + y) / quantum_) - reference_;
    s.read = y;
    const double e = -y;
    double u = e;
    int i = n_;
    for (const auto& c : disc_.sections) {  // transposed direct form II, state in v
      const double out = c.b0 * u + s.v(i);
      s.v(i) = c.b1 * u - c.a1 * out + s.v(i + 1);
      s.v(i + 1) = c.b2 * u - c.a2 * out;
      u = out;
      i += 2;
    }
    // The integral path and the command as runtime::ServoComp::step computes them.
    double& integ = s.v(k);
    double& e_prev = s.v(k + 1);
    if (disc_.ki != 0.0)
      runtime::advance_integral(integ, e, e_prev, disc_.ki, T_, disc_.integral_rule, rules_.integral_sign_change_factor,
                                rules_.integral_limit);
    e_prev = e;
    u = std::clamp(u + integ, -rules_.output_limit, rules_.output_limit);
    if (dac_) u = runtime::dac_output(u * rules_.counts_per_unit, rules_.dac_bits) / rules_.counts_per_unit;
    for (const auto& seg : segments_) {
      const double us = seg.input < 0 ? u : s.v(seg.input);
      const double dt = seg.length / kSubsteps;
      for (int j = 0; j < kSubsteps; ++j) {
        const auto x0 = s.v.head(np_);
        PlantVector x1(np_);  // on the stack: this runs 10^6 times a simulation
        x1.noalias() = seg.sub.Phi * x0;
        x1 += seg.sub.Gamma * us;
        s.el = model::follow_hermite(el_, s.el, ss_.C.dot(x0), ss_.C.dot(x1), dt * (ca_.dot(x0) + cb_ * us),
                                     dt * (ca_.dot(x1) + cb_ * us));
        s.v.head(np_) = x1;
      }
    }
    for (int d = m_ - 1; d >= 1; --d) s.v(np_ + d) = s.v(np_ + d - 1);  // u[k-d-1] <- u[k-d]
    if (m_ > 0) s.v(np_) = u;
    s.v(k + 2) = s.el.y;
  }

  // The state on the predicted cycle at the phase where x crosses zero going up: the plant at
  // its sinusoidal steady state for the cycle's command, the integral at its phasor, the
  // element on its periodic branch.
  State on_cycle(const LimitCycle& p, const model::Compensator& comp) const {
    State s;
    s.v = VectorXd::Zero(dim());
    const double A = p.amplitude_rad, w = p.w_rad_s;
    const C N = model::describing_function(el_, A);
    const C E = -N * A;                   // error phasor (x = Im(A e^{jwt}))
    const C U = comp.tf.at(w) * E;        // command phasor
    // Plant state phasor (jw I - A)^-1 B U in the realization the loop integrates. With a delay
    // the plant sees the command delay late, and the delay states hold the commands of the past
    // samples, u[k-1] .. u[k-m].
    const C sw(0.0, w);
    const Eigen::VectorXcd X =
        dense::lu_solve(Eigen::MatrixXcd(sw * Eigen::MatrixXcd::Identity(np_, np_) - ss_.A.cast<C>()),
                        Eigen::VectorXcd(ss_.B.cast<C>() * (U * std::polar(1.0, -w * delay_))));
    for (int i = 0; i < np_; ++i) s.v(i) = X(i).imag();
    for (int i = np_; i < n_; ++i) s.v(i) = (U * std::polar(1.0, -w * T_ * (i - np_ + 1))).imag();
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

 private:
  static constexpr int kSubsteps = 4;
  using PlantVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, lti::kMaxDegree, 1>;

  // A stretch of the period under one command: its length and its substep's exact ZOH.
  struct Segment {
    double length = 0.0;  ///< Unit: [s]
    int input = -1;       ///< the state holding the command (-1: this sample's)
    lti::DiscreteStateSpace sub;
  };
  static Segment segment(const lti::TransferFunction& plant, double length, int input) {
    return {length, input, lti::zoh_state_space(plant, length / kSubsteps, 0.0)};
  }

  const model::Nonlinearity& el_;
  double T_;
  double delay_;
  double noise_ = 0.0, quantum_ = 0.0, reference_ = 0.0;
  bool dac_ = false;
  model::ServoRules rules_;  // none by default: the integral runs free, the command unlimited
  mutable std::mt19937_64 rng_;
  mutable std::normal_distribution<double> gauss_;
  model::DiscreteCompensator disc_;
  lti::StateSpaceModel ss_;
  Eigen::RowVectorXd ca_;  ///< C A: the output's slope is C A x + C B u
  double cb_ = 0.0;
  std::vector<Segment> segments_;
  int np_ = 0, m_ = 0, n_ = 0, ns_ = 0;
};

double spectral_radius(const MatrixXd& M) {
  double mx = 0.0;
  for (const auto& m : lti::eigenvalues(M, false)) mx = std::max(mx, std::abs(m));
  return mx;
}

struct Measured {
  bool oscillating = false;
  double ax = 0, ay = 0, w = 0;
  double period_samples = 0;
  double band_low = 0, band_high = 0;  ///< the least and the greatest period's amplitude of x
  double ax_mean = 0, ay_mean = 0;     ///< the mean period's amplitude of x and of y
  double read_amplitude = 0, read_w = 0;  ///< of what the loop read, as measure_hunting measures a log
  bool periodic = false;
  bool growing = false;  ///< not oscillating because the oscillation grows
};

Measured measure(const Loop& loop, Loop::State& s, long samples, double T, double threshold) {
  std::vector<double> xs, ys, reads;
  xs.reserve(static_cast<std::size_t>(samples));
  ys.reserve(static_cast<std::size_t>(samples));
  reads.reserve(static_cast<std::size_t>(samples));
  for (long k = 0; k < samples; ++k) {
    loop.step(s);
    xs.push_back(loop.x_of(s));
    ys.push_back(s.el.y);
    reads.push_back(s.read);
  }
  Measured m;
  // The mean period's amplitude (0 without a whole period).
  const auto mean = [](const std::vector<double>& v) {
    double sum = 0.0;
    for (const double a : v) sum += a;
    return v.empty() ? 0.0 : sum / static_cast<double>(v.size());
  };
  if (const detail::Oscillation r = detail::oscillation_of(reads); r.ups.size() >= 2 && !r.amplitudes.empty()) {
    m.read_amplitude = mean(r.amplitudes);
    m.read_w = 2.0 * std::numbers::pi / (r.period_samples() * T);
  }
  const detail::Oscillation ox = detail::oscillation_of(xs), oy = detail::oscillation_of(ys);
  const auto [ymin, ymax] = std::minmax_element(ys.begin(), ys.end());
  m.ax = ox.half_range;
  m.ay = 0.5 * (*ymax - *ymin);
  m.ax_mean = mean(ox.amplitudes);
  m.ay_mean = mean(oy.amplitudes);
  if (ox.ups.size() >= 3 && m.ay > 1e-6 * std::max(threshold, 1e-12)) {
    m.period_samples = ox.period_samples();
    m.w = 2.0 * std::numbers::pi / (m.period_samples * T);
    m.oscillating = true;
    // Each whole period's amplitude (half its peak-to-peak of x): the band the oscillation keeps.
    const auto [lo, hi] = std::minmax_element(ox.amplitudes.begin(), ox.amplitudes.end());
    m.band_low = *lo;
    m.band_high = *hi;
    // Settled, not a transient still dying out or growing: the last periods' amplitude within
    // 20 % of the first ones' (a decaying oscillation measured after 300 s is not a cycle).
    const double first = ox.first_third, last = ox.last_third;
    if (!(last > 0.8 * first && last < 1.25 * first)) {
      m.oscillating = false;
      m.growing = last >= 1.25 * first;
      return m;
    }
    // Periodic when the last half of the run repeats after a whole number of samples near a
    // multiple (up to 4) of the period; else quasi-periodic (or chaotic).
    const long len = static_cast<long>(xs.size());
    m.periodic = false;
    for (int j = 1; j <= 4 && !m.periodic; ++j)
      for (int dp = -2; dp <= 2 && !m.periodic; ++dp) {
        const long P = std::lround(j * m.period_samples) + dp;
        if (P < 1 || 2 * P > len) continue;
        double worst = 0.0;
        for (long k = len / 2; k < len && worst <= 1e-7 * m.ax; ++k) worst = std::max(worst, std::abs(xs[k] - xs[k - P]));
        m.periodic = worst <= 1e-7 * m.ax;
      }
  }
  return m;
}

// The resolver's count the loop reads the joint in (0: none), once the options' measurement is one.
double quantum_of(const CycleSimOptions& opt) {
  if (opt.resolver_bits != 0 && (opt.resolver_bits < 2 || opt.resolver_bits > 24))
    throw UsageError(fmt::format("`CycleSimOptions::resolver_bits` {} must be 2 to 24 (0: no resolver)", opt.resolver_bits));
  if (!std::isfinite(opt.reference_rad))
    throw UsageError(fmt::format("`CycleSimOptions::reference_rad` {} must be a finite angle", opt.reference_rad));
  return resolver_count_rad(opt.resolver_bits);
}

// The sections the simulated loop runs: the given ones (at the options' rate), or Tustin's.
model::DiscreteCompensator runs(const model::Compensator& comp, const CycleSimOptions& opt) {
  if (opt.servo) opt.servo->validate("CycleSimOptions::servo");
  if (!opt.discrete) return model::discretize(comp, 1.0 / opt.sample_rate_hz, {});
  if (!model::runs_at(*opt.discrete, opt.sample_rate_hz))
    throw UsageError(fmt::format("`CycleSimOptions::sample_rate_hz` {:g} Hz is not the rate of the sections the loop runs "
                                 "({:g} Hz)",
                                 opt.sample_rate_hz, 1.0 / opt.discrete->sample_time_s));
  return *opt.discrete;
}

// An unstable cycle whose sampled orbit closes after no whole number of samples: the sampled
// loop's cycle is then an invariant curve, not a periodic orbit (its frequency is the loop's own,
// not a fraction of the rate; the piecewise-linear elements' cycles are so), and no shooting
// closes it. It is the edge between the runs that come to rest and those that grow: bisecting
// the scale of a state between a run that dies out and one that grows puts a run on the cycle's
// stable manifold, which it follows until the cycle's multiplier, each period, has carried the
// bisection's last gap to a visible size; re-bisected there, the run goes on along the cycle
// (edge tracking). What it measures is the cycle the loop leaves, both ways.
struct Edge {
  std::vector<double> xs, ys;  ///< the run along the cycle, a sample each (from its first period on)
  Loop::State on;              ///< the run's last state that the bisection put on the cycle
  double multiplier = 0.0;     ///< the gap between the two sides' runs, grown a period (geometric mean)
  std::string failed;          ///< why no edge was found (empty: found)
};

Loop::State scaled(Loop::State s, double f) {
  s.v *= f;
  s.el.x *= f;
  s.el.y *= f;
  return s;
}

// What the loop does near an orbit x of `repeat` samples and amplitude a: runs from it scaled by
// 1 -+ 2 %, 30 repeats each, measured over 10. It keeps the orbit when both settle back within
// 1 %; the band they keep, and whether it repeats.
struct NearRuns {
  bool settles = true;
  double band_low = 1e300, band_high = 0.0;
  bool periodic = true;
};
NearRuns runs_near(const Loop& loop, const Loop::State& x, double a, long repeat, double T, double threshold) {
  constexpr double kNudge = 0.02;
  NearRuns n;
  for (const double f : {1.0 - kNudge, 1.0 + kNudge}) {
    Loop::State z = scaled(x, f);
    for (long k = 0; k < 30 * repeat; ++k) loop.step(z);
    const Measured m = measure(loop, z, 10 * repeat, T, threshold);
    n.settles = n.settles && m.oscillating && std::abs(m.band_low - a) < 0.5 * kNudge * a &&
                std::abs(m.band_high - a) < 0.5 * kNudge * a;
    if (m.oscillating) {
      n.band_low = std::min(n.band_low, m.band_low);
      n.band_high = std::max(n.band_high, m.band_high);
      n.periodic = n.periodic && m.periodic;
    }
  }
  return n;
}

// Where a run from s goes: -1 it dies out (a period's peak |x| under half of a), +1 it grows
// (|x| over twice a), 0 neither within max_samples.
int fate(const Loop& loop, Loop::State s, double a, long period, long max_samples) {
  double peak = 0.0;
  for (long k = 1; k <= max_samples; ++k) {
    loop.step(s);
    const double x = std::abs(loop.x_of(s));
    if (x > 2.0 * a) return 1;
    peak = std::max(peak, x);
    if (k % period == 0) {
      if (k > period && peak < 0.5 * a) return -1;
      peak = 0.0;
    }
  }
  return 0;
}

Edge track_edge(const Loop& loop, const Loop::State& seed, double a, double period_samples, int periods) {
  Edge e;
  const long period = std::max<long>(2, std::lround(period_samples));
  const long horizon = 400L * period;
  // A bracket on the seed's scale: the seed's side, then the other side's nearest scale.
  double lo = 1.0, hi = 1.0;
  const int f1 = fate(loop, seed, a, period, horizon);
  if (f1 == 0) {
    e.failed = "a run from the predicted cycle neither comes to rest nor grows";
    return e;
  }
  bool bracketed = false;
  for (const double step : {0.1, 0.25, 0.5}) {
    const double f = f1 < 0 ? 1.0 + step : 1.0 - step;
    const int side = fate(loop, scaled(seed, f), a, period, horizon);
    if (side == -f1) {
      (f1 < 0 ? hi : lo) = f;
      bracketed = true;
      break;
    }
  }
  if (!bracketed) {
    e.failed = fmt::format("runs from the predicted cycle scaled by 0.5 to 1.5 all {}: no unstable cycle between rest and "
                           "growth there",
                           f1 < 0 ? "come to rest" : "grow");
    return e;
  }
  Loop::State base = seed;
  double gaps = 0.0;   // log of the gaps' growth, summed over the stretches
  double spans = 0.0;  // ... over this many periods
  const long total = static_cast<long>(periods) * period;
  for (int stretch = 0; stretch < 64 && static_cast<long>(e.xs.size()) < total; ++stretch) {
    for (int it = 0; it < 80 && hi - lo > 4e-16 * hi; ++it) {
      const double mid = 0.5 * (lo + hi);
      const int side = fate(loop, scaled(base, mid), a, period, horizon);
      if (side == 0) {  // it stays near the cycle for 400 periods: the bisection cannot say which side
        e.failed = "a run near the cycle neither comes to rest nor grows within 400 periods: too weakly unstable to "
                   "track its edge";
        return e;
      }
      (side < 0 ? lo : hi) = mid;
    }
    // The two sides' runs, side by side, until they part by 1e-6 of the state (the lower one
    // is the run along the cycle).
    Loop::State l = scaled(base, lo), h = scaled(base, hi);
    std::vector<double> log_gap;  // a sample each
    double gap = (h.v - l.v).norm();
    while (gap < 1e-6 * std::max(l.v.norm(), 1e-300) && static_cast<long>(log_gap.size()) < horizon) {
      loop.step(l);
      loop.step(h);
      gap = (h.v - l.v).norm();
      log_gap.push_back(std::log(std::max(gap, 1e-300)));
      if (stretch > 0 || static_cast<long>(log_gap.size()) > 2 * period) {  // the seed's first periods: its transient onto the cycle
        e.xs.push_back(loop.x_of(l));
        e.ys.push_back(l.el.y);
      }
    }
    const long k = static_cast<long>(log_gap.size());
    if (!(k < horizon)) {
      e.failed = "the runs either side of the cycle do not part";
      return e;
    }
    // The gap's growth: the least-squares slope of its log over the stretch's second half (the
    // first holds the seed's other directions dying out, and the gap swings within a period;
    // a strongly unstable cycle's stretch is a few periods, its growth then dominating).
    if (k >= 4) {
      double n = 0, st = 0, sg = 0, stt = 0, stg = 0;
      for (long i = k / 2; i < k; ++i) {
        const double t = static_cast<double>(i);
        n += 1;
        st += t;
        sg += log_gap[static_cast<std::size_t>(i)];
        stt += t * t;
        stg += t * log_gap[static_cast<std::size_t>(i)];
      }
      gaps += (n * stg - st * sg) / (n * stt - st * st) * static_cast<double>(k - k / 2);
      spans += static_cast<double>(k - k / 2) / period_samples;
    }
    // Go on from the lower run: a bracket of its scale by 1e-5, widened where needed.
    base = l;
    bracketed = false;
    for (const double w : {1e-5, 1e-4, 1e-3, 1e-2}) {
      lo = 1.0 - w;
      hi = 1.0 + w;
      if (fate(loop, scaled(base, lo), a, period, horizon) < 0 && fate(loop, scaled(base, hi), a, period, horizon) > 0) {
        bracketed = true;
        break;
      }
    }
    if (!bracketed) {
      e.failed = "the run along the cycle left it before it was bracketed again";
      return e;
    }
  }
  e.multiplier = spans > 0.0 ? std::exp(gaps / spans) : 0.0;
  e.on = base;
  return e;
}

// exact_cycle with measurement noise: noise has no periodic orbit, so the orbit is the noiseless
// loop's, and what the loop as the rig runs it does from there is the rig's answer: the seeded
// noise, the resolver and the DAC, started on the orbit, settled and measured as simulate_cycle
// does. An unstable orbit is left (noise is a perturbation that never stops); a stable one is
// kept, or knocked off to rest or to another cycle when the noise is large against it.
OrbitUnderNoise under_noise(const Loop& quiet, const Loop::State& on, const ExactCycle& orbit, double quantum,
                            const CycleSimOptions& opt, double threshold) {
  Loop loop = quiet;
  loop.measure_with(opt.noise_rad, quantum, opt.reference_rad, opt.seed, true);
  const double T = 1.0 / opt.sample_rate_hz, period = 2.0 * std::numbers::pi / orbit.w_rad_s;
  Loop::State s = on;
  const long settle = static_cast<long>(std::max(300.0, opt.settle_periods * period) / T);
  for (long k = 0; k < settle; ++k) loop.step(s);
  const Measured m = measure(loop, s, static_cast<long>(opt.measure_periods * period / T), T, threshold);
  OrbitUnderNoise u;
  u.noise_rad = opt.noise_rad;
  u.seed = opt.seed;
  const std::string with = fmt::format("with noise of {:.4g} mrad (seed {}), the loop started on the orbit", opt.noise_rad * 1e3,
                                       opt.seed);
  if (!m.oscillating) {
    // Not a cycle of steady amplitude: grown, at rest, or moved about by the noise.
    u.note = with + (m.growing                                       ? " leaves it: the oscillation grows"
                     : m.ay < kNoiseKeepsOrbit * orbit.joint_amplitude_rad ? " leaves it: it comes to rest"
                                                                     : fmt::format(" leaves it: it moves the joint by up to {:.4g} "
                                                                                   "mrad but keeps no cycle of steady amplitude",
                                                                                   m.ay * 1e3));
    return u;
  }
  u.amplitude_rad = m.ax_mean;
  u.joint_amplitude_rad = m.ay_mean;
  u.w_rad_s = m.w;
  u.band_low_rad = m.band_low;
  u.band_high_rad = m.band_high;
  const double ea = m.ax_mean / orbit.amplitude_rad - 1.0, ew = m.w / orbit.w_rad_s - 1.0;
  u.keeps = std::abs(ea) <= kNoiseKeepsOrbit && std::abs(ew) <= kNoiseKeepsOrbit;
  u.note = fmt::format("{} {}: a band of {:.4g} to {:.4g} mrad, a mean {:.4g} mrad ({:+.1f} %) at {:.4g} rad/s ({:+.1f} %){}",
                       with, u.keeps ? "keeps it" : "leaves it", m.band_low * 1e3, m.band_high * 1e3, m.ax_mean * 1e3,
                       100.0 * ea, m.w, 100.0 * ew,
                       u.keeps ? "" : fmt::format(", not within {:g} % of the orbit", 100.0 * kNoiseKeepsOrbit));
  return u;
}

// With the rig's resolver in the loop the map reads the joint in whole counts: it has no
// derivative to shoot with, but its orbit closes exactly in another way, the reading repeating
// sample for sample. So the orbit is the one the loop settles into (the command through the
// servo's DAC too: the loop as it runs), its reading's exact repeat the closing condition; the
// verdict is the runs' from it scaled by 1 -+ 2 %, as for the smooth loop; a rounding has no
// multipliers (NaN). Noise has no orbit: this is the noiseless loop's.
ExactCycle quantized_orbit(Loop& loop, const LimitCycle& p, const model::Compensator& comp, double quantum,
                           const CycleSimOptions& opt, double threshold, std::optional<Loop::State>& on) {
  const double T = 1.0 / opt.sample_rate_hz;
  loop.measure_with(0.0, quantum, opt.reference_rad, opt.seed, true);
  ExactCycle r;
  Loop::State s = loop.on_cycle(p, comp);
  const double period = 2.0 * std::numbers::pi / p.w_rad_s;
  const long settle = static_cast<long>(std::max(300.0, opt.settle_periods * period) / T);
  for (long k = 0; k < settle; ++k) loop.step(s);
  const Measured m = measure(loop, s, static_cast<long>(opt.measure_periods * period / T), T, threshold);
  if (!m.oscillating) {
    r.note = m.growing ? "the oscillation grows without settling: no orbit" : "the loop came to rest: no orbit";
    return r;
  }
  // The reading over 16 of its periods; the least repeat of up to 4 periods that holds over the
  // record's last two thirds (at least twice).
  const long p0 = std::max<long>(2, std::lround(m.period_samples));
  const long len = 16 * p0 + 16;
  std::vector<double> reads;
  std::vector<Loop::State> states;
  reads.reserve(static_cast<std::size_t>(len));
  states.reserve(static_cast<std::size_t>(len));
  for (long k = 0; k < len; ++k) {
    loop.step(s);
    reads.push_back(s.read);
    states.push_back(s);
  }
  long repeat = 0;
  for (long P = 1; P <= 4 * p0 + 4 && repeat == 0; ++P) {
    bool same = true;
    for (long k = len / 3; k + P < len && same; ++k) same = reads[static_cast<std::size_t>(k + P)] == reads[static_cast<std::size_t>(k)];
    if (same) repeat = P;
  }
  // Closed: the other states back where they were after the repeat, to 1e-9 (a reading can
  // repeat for many periods while a free integral creeps towards the next count).
  const double residual = repeat == 0 ? INFINITY
                                      : (states.back().v - states[static_cast<std::size_t>(len - 1 - repeat)].v).norm() /
                                            std::max(1e-300, states.back().v.norm());
  r.read_amplitude_rad = m.read_amplitude;
  r.read_w_rad_s = m.read_w;
  if (!(residual < 1e-9)) {
    r.band_low_rad = m.band_low;
    r.band_high_rad = m.band_high;
    r.quasi_periodic = true;
    r.note = repeat == 0 ? fmt::format("read through the resolver the loop never repeats within 4 of its periods: it settles "
                                       "into a quasi-periodic band of {:.4g} to {:.4g} mrad at a mean {:.4g} rad/s",
                                       m.band_low * 1e3, m.band_high * 1e3, m.w)
                         : fmt::format("read through the resolver the loop's reading repeats every {} samples but its other "
                                       "states move by {:.2g} a repeat: no orbit; it keeps a band of {:.4g} to {:.4g} mrad "
                                       "at a mean {:.4g} rad/s",
                                       repeat, residual, m.band_low * 1e3, m.band_high * 1e3, m.w);
    return r;
  }
  // The orbit: the record's last repeat.
  const auto last = states.end() - repeat;
  double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
  for (auto it = last; it != states.end(); ++it) {
    xmin = std::min(xmin, loop.x_of(*it));
    xmax = std::max(xmax, loop.x_of(*it));
    ymin = std::min(ymin, it->el.y);
    ymax = std::max(ymax, it->el.y);
  }
  const double a = 0.5 * (xmax - xmin);
  const long cycles = std::max<long>(1, std::lround(static_cast<double>(repeat) / m.period_samples));
  const NearRuns near = runs_near(loop, states.back(), a, repeat, T, threshold);
  r.found = true;
  on = states.back();
  r.stable = near.settles;
  r.amplitude_rad = a;
  r.joint_amplitude_rad = 0.5 * (ymax - ymin);
  r.w_rad_s = 2.0 * std::numbers::pi * static_cast<double>(cycles) / (static_cast<double>(repeat) * T);
  r.period_samples = static_cast<int>(repeat);
  r.max_multiplier = std::numeric_limits<double>::quiet_NaN();
  if (near.settles) {
    r.band_low_rad = near.band_low;
    r.band_high_rad = near.band_high;
  }
  r.note = fmt::format("read through the resolver (counts of {:.4g} mrad), the orbit the loop settles into: its reading repeats "
                       "exactly every {} samples ({} period{}; the other states to {:.1g}); a rounding has no multipliers, the "
                       "verdict is the runs' started 2 % off it",
                       quantum * 1e3, repeat, cycles, cycles == 1 ? "" : "s", residual);
  return r;
}

}  // namespace

ExactCycle simulate_cycle(const model::Compensator& comp, const lti::TransferFunction& plant, const model::Nonlinearity& el,
                          const LimitCycle& p, const CycleSimOptions& opt) {
  const double T = 1.0 / opt.sample_rate_hz;
  if (!(opt.noise_rad >= 0.0 && std::isfinite(opt.noise_rad)))
    throw UsageError(fmt::format("`CycleSimOptions::noise_rad` {} must be a finite angle >= 0", opt.noise_rad));
  Loop loop(runs(comp, opt), plant, el, T, opt.input_delay_s, opt.servo);
  const double quantum = quantum_of(opt);
  loop.measure_with(opt.noise_rad, quantum, opt.reference_rad, opt.seed, true);
  Loop::State s = loop.on_cycle(p, comp);
  const double period = 2.0 * std::numbers::pi / p.w_rad_s;
  const long settle = static_cast<long>(std::max(300.0, opt.settle_periods * period) / T);
  for (long k = 0; k < settle; ++k) loop.step(s);
  const long meas = static_cast<long>(opt.measure_periods * period / T);
  const Measured m = measure(loop, s, meas, T, el.threshold());
  ExactCycle r;
  if (!m.oscillating) {
    r.note = m.growing ? "the oscillation grows without settling" : "the loop came to rest";
    return r;
  }
  r.found = true;
  r.amplitude_rad = m.ax;
  r.joint_amplitude_rad = m.ay;
  r.w_rad_s = m.w;
  r.period_samples = static_cast<int>(std::lround(m.period_samples));
  r.stable = true;  // it is what the loop settled into
  r.band_low_rad = m.band_low;
  r.band_high_rad = m.band_high;
  r.read_amplitude_rad = m.read_amplitude;
  r.read_w_rad_s = m.read_w;
  r.quasi_periodic = !m.periodic && !(opt.noise_rad > 0.0);
  const double cycle = el.output_is_joint() ? m.ay : m.ax;
  if (quantum > 0.0 && cycle < quantum)
    r.note = fmt::format("the cycle ({:.4g} mrad) is under one resolver count ({:.4g} mrad): the quantizer dominates it",
                         cycle * 1e3, quantum * 1e3);
  return r;
}

namespace {

// The noiseless loop's orbit, and a state on it (`on`) where one is found.
ExactCycle exact_orbit(const model::Compensator& comp, const lti::TransferFunction& plant, const model::Nonlinearity& el,
                       const LimitCycle& p, const CycleSimOptions& opt, std::optional<Loop::State>& on) {
  const double T = 1.0 / opt.sample_rate_hz;
  if (const double quantum = quantum_of(opt); quantum > 0.0) {
    Loop quantized(runs(comp, opt), plant, el, T, opt.input_delay_s, opt.servo);
    return quantized_orbit(quantized, p, comp, quantum, opt, el.threshold(), on);
  }
  const Loop loop(runs(comp, opt), plant, el, T, opt.input_delay_s, opt.servo);
  ExactCycle r;
  // Seed: the simulated orbit (for an unstable prediction the simulation drifts away; then the
  // predicted cycle itself is the seed).
  Loop::State s = loop.on_cycle(p, comp);
  const double period = 2.0 * std::numbers::pi / p.w_rad_s;
  double period_samples = period / T;
  double seed_amplitude = 0.0;  // the simulated orbit's, when there is one
  std::optional<Measured> settled;  // what the loop settled into, when it did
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
    settled = m;
  }
  const double seed_scale = s.v.norm();
  const int dim = loop.dim();
  const int yi = loop.y_index();
  auto flow = [&](const Loop::State& a, long N) {
    Loop::State b = a;
    for (long k = 0; k < N; ++k) loop.step(b);
    return b;
  };
  // dF^N/ds by forward differences with a step far below the motion per sample, so that no event
  // of the element moves to another sample: the derivative of the map on its pattern of events.
  auto jacobian = [&](const Loop::State& x, const Loop::State& fx, int N, MatrixXd& M) {
    for (int j = 0; j < dim; ++j) {
      Loop::State xp = x;
      const double h = 1e-8 * std::max(std::abs(x.v(j)), 1e-6 * p.amplitude_rad + 1e-12);
      xp.v(j) += h;
      if (j == yi) xp.el.y = xp.v(j);
      M.col(j) = (flow(xp, N).v - fx.v) / h;
    }
  };
  const int n0 = static_cast<int>(std::lround(period_samples));
  std::string rejected;  // why the last orbit that closed was not taken
  // Align the seed with an upward crossing of x, where the element slides and the map is smooth
  // (the predicted cycle's state is there already: stepping an unstable one a period to the next
  // crossing would only carry it away).
  for (int k = 0; p.stable && k < static_cast<int>(2 * period_samples) + 2; ++k) {
    const double x0 = loop.x_of(s);
    Loop::State n = s;
    loop.step(n);
    const double x1 = loop.x_of(n);
    s = n;
    if (x0 < 0.0 && x1 >= 0.0) break;
  }
  for (int dn : {0, 1, -1, 2, -2, 3, -3}) {
    const int N = n0 + dn;
    if (N < 4) continue;
    Loop::State x = s;
    double res = 1e300;
    MatrixXd M(dim, dim);
    double last = 1e300;
    int worse = 0;
    // Closed: to 1e-9, times the orbit's largest multiplier (what rounding in the N samples is
    // amplified by: 1e-8 is as close as an orbit with |m| = 180 closes in double precision).
    double tol = 1e-9;
    for (int it = 0; it < 12; ++it) {
      const Loop::State fx = flow(x, N);
      const VectorXd g = fx.v - x.v;
      res = g.norm() / std::max(1e-300, x.v.norm());
      if (res < 1e-11) break;
      // On a fixed pattern of events the map is affine and Newton closes in a step or two; a
      // residual that keeps growing means this N has no orbit here.
      if (res > last && ++worse >= 2) break;
      last = res;
      jacobian(x, fx, N, M);
      tol = 1e-9 * std::max(1.0, spectral_radius(M));
      VectorXd dx = dense::least_squares(M - MatrixXd::Identity(dim, dim), -g);
      if (!dx.allFinite()) break;
      // A step at most a quarter of the state: the map is piecewise smooth, and a full step from
      // one piece can land on another piece's fixed point (rest, for an unstable cycle).
      const double cap = 0.25 * x.v.norm();
      if (dx.norm() > cap) dx *= cap / dx.norm();
      x.v += dx;
      x.el.y = x.v(yi);
    }
    // Closed in absolute terms too: against the seed's size, not the orbit's own (a Newton run
    // off to a huge state closes "relatively" on nothing).
    const double abs_res = (flow(x, N).v - x.v).norm() / std::max(1e-300, seed_scale);
    if (res < tol && !(abs_res < 100.0 * tol)) {
      rejected = fmt::format("the orbit of {} samples closes only relative to its own size (residual {:.2g} of the "
                             "seed's)", N, abs_res);
      continue;
    }
    if (res < tol) {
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
      // Its Floquet multipliers, on its pattern of events.
      jacobian(x, flow(x, N), N, M);
      const double mx = spectral_radius(M);
      // And what the loop does near it: runs from the orbit scaled by 1 -+ 2 %, 40 periods each.
      // A sampled loop's events fall in whole samples, and the map jumps where one moves to the
      // next sample (a stiction breakaway's drop reaching the controller a sample later): the
      // orbit can be unstable on its own pattern while the jumps keep the loop in a narrow band
      // around it. The verdict is what the loop does; the multipliers must not contradict it.
      const auto [settles, band_low, band_high, periodic] = runs_near(loop, x, a, N, T, el.threshold());
      if (mx < 1.0 && !settles)
        throw NumericalError(fmt::format("the orbit of {} samples ({:.4g} rad at {:.4g} rad/s) has Floquet multipliers "
                                         "inside the unit circle (largest {:.4g}), but runs started 2 % off it do not "
                                         "settle back",
                                         N, a, w, mx));
      r.found = true;
      on = x;
      r.stable = settles;
      if (settles) {
        r.band_low_rad = band_low;
        r.band_high_rad = band_high;
        r.quasi_periodic = !periodic;
      }
      if (settles && mx >= 1.0)
        r.note = fmt::format("the orbit itself is unstable on its pattern of sample events (|m| = {:.3g}); the loop "
                             "stays in a band around it ({:.4g} to {:.4g} mrad{})",
                             mx, band_low * 1e3, band_high * 1e3, periodic ? "" : ", quasi-periodic");
      if (!settles)
        r.note = fmt::format("runs started 2 % inside and outside the orbit do not settle back onto it (|m| = {:.3g})", mx);
      r.amplitude_rad = a;
      r.joint_amplitude_rad = 0.5 * (ymax - ymin);
      r.period_samples = N;
      r.w_rad_s = w;
      r.max_multiplier = mx;
      return r;
    }
  }
  if (!p.stable) {
    // Unstable, and no orbit closes: the cycle the loop leaves, tracked on its edge.
    constexpr int kEdgePeriods = 30;
    const Edge e = track_edge(loop, loop.on_cycle(p, comp), p.amplitude_rad, period_samples, kEdgePeriods);
    if (!e.failed.empty()) {
      r.note = (rejected.empty() ? "no orbit closes after a whole number of samples near the predicted period" : rejected) +
               "; " + e.failed;
      return r;
    }
    const detail::Oscillation o = detail::oscillation_of(e.xs);
    if (o.amplitudes.size() < 4) {
      r.note = "no orbit closes after a whole number of samples, and the edge between rest and growth was tracked over "
               "fewer than 4 periods";
      return r;
    }
    double sum = 0.0;
    for (const double v : o.amplitudes) sum += v;
    const double a = sum / static_cast<double>(o.amplitudes.size());
    const auto [lo, hi] = std::minmax_element(o.amplitudes.begin(), o.amplitudes.end());
    const auto [ymin, ymax] = std::minmax_element(e.ys.begin(), e.ys.end());
    // The two sides' runs part: the cycle is unstable, as Loeb's criterion says. They part by
    // the multiplier a period; one under 1 would contradict both.
    if (!(e.multiplier > 1.0))
      throw NumericalError(fmt::format("the unstable cycle at {:.4g} rad: the runs either side of it part by a factor {:.4g} a "
                                       "period, which is not growth",
                                       a, e.multiplier));
    r.found = true;
    on = e.on;
    r.stable = false;
    r.amplitude_rad = a;
    r.joint_amplitude_rad = 0.5 * (*ymax - *ymin);
    r.w_rad_s = 2.0 * std::numbers::pi / (o.period_samples() * T);
    r.period_samples = static_cast<int>(std::lround(o.period_samples()));
    r.max_multiplier = e.multiplier;
    r.band_low_rad = *lo;
    r.band_high_rad = *hi;
    r.quasi_periodic = true;
    r.note = fmt::format("no orbit closes after a whole number of samples: the cycle is the edge between runs that come to "
                         "rest and runs that grow ({:.4g} to {:.4g} rad, tracked over {} periods, quasi-periodic); each "
                         "period carries a run off it by a factor of {:.3g}",
                         *lo, *hi, o.amplitudes.size(), e.multiplier);
    return r;
  }
  if (!rejected.empty()) {
    r.note = rejected;
  } else if (settled) {
    // No orbit, but an attractor: say what it is.
    r.band_low_rad = settled->band_low;
    r.band_high_rad = settled->band_high;
    r.quasi_periodic = !settled->periodic;
    r.note = fmt::format("no orbit closes after a whole number of samples near the simulated period: the loop settles "
                         "into {} band of {:.4g} to {:.4g} mrad at a mean {:.4g} rad/s",
                         settled->periodic ? "a periodic" : "a quasi-periodic", settled->band_low * 1e3,
                         settled->band_high * 1e3, settled->w);
  } else {
    r.note = "no orbit closes after a whole number of samples near the predicted period";
  }
  return r;
}

}  // namespace

ExactCycle exact_cycle(const model::Compensator& comp, const lti::TransferFunction& plant, const model::Nonlinearity& el,
                       const LimitCycle& p, const CycleSimOptions& opt) {
  if (!(opt.noise_rad >= 0.0 && std::isfinite(opt.noise_rad)))
    throw UsageError(fmt::format("`CycleSimOptions::noise_rad` {} must be a finite angle >= 0", opt.noise_rad));
  std::optional<Loop::State> on;
  ExactCycle r = exact_orbit(comp, plant, el, p, opt, on);
  if (opt.noise_rad > 0.0 && r.found && on) {
    const Loop loop(runs(comp, opt), plant, el, 1.0 / opt.sample_rate_hz, opt.input_delay_s, opt.servo);
    r.under_noise = under_noise(loop, *on, r, quantum_of(opt), opt, el.threshold());
  }
  return r;
}

}  // namespace loopsmith::analysis
