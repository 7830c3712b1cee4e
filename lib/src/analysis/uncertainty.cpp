#include "loopsmith/analysis/uncertainty.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdint>
#include <fmt/format.h>
#include <numbers>
#include <random>

#include "detail/dense.hpp"
#include "detail/parallel.hpp"
#include "loopsmith/error.hpp"

namespace loopsmith::analysis {

namespace {

using cd = std::complex<double>;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kDbPerNeper = 20.0 / std::numbers::ln10;
constexpr double kDegPerRad = 180.0 / std::numbers::pi;

// The q-quantile of the values (linear between order statistics), by selection: the cloud is
// reordered, not sorted (a million samples a figure).
double quantile(std::vector<double>& v, double q) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(std::floor(pos));
  const double f = pos - static_cast<double>(i);
  const auto at = v.begin() + static_cast<std::ptrdiff_t>(i);
  std::nth_element(v.begin(), at, v.end());
  const double a = *at;
  if (i + 1 >= v.size() || f == 0.0) return a;
  const double b = *std::min_element(at + 1, v.end());
  if (a == b) return a;
  // Between a failing sample's infinity and a finite value: the farther of the two (no number
  // lies between them; -inf + f inf would be NaN).
  if (!std::isfinite(a) || !std::isfinite(b)) return q < 0.5 ? a : b;
  return a + f * (b - a);
}

// A generator of its own for sample i: splitmix64 of (seed, i), so the cloud is the same on any
// number of threads.
std::uint64_t splitmix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

// SplitMix64 as a generator (a sample's stream: seeding a Mersenne twister for each sample cost
// more than the sample's margins).
struct SplitMix {
  using result_type = std::uint64_t;
  std::uint64_t state;
  static constexpr result_type min() { return 0; }
  static constexpr result_type max() { return ~result_type{0}; }
  result_type operator()() {
    const result_type r = splitmix(state);
    state += 0x9E3779B97F4A7C15ULL;
    return r;
  }
};

// A plant's coefficient uncertainty as the two methods use it: the nominal coefficients, the
// covariance, the central-difference steps, and draws theta + A x (A = V sqrt(Lambda)).
class ParameterCloud {
 public:
  ParameterCloud(const model::Plant& p, std::uint64_t seed, std::size_t plant_index) : p_(p) {
    const model::PlantUncertainty& pu = *p.uncertainty;
    n_ = pu.parameters.size();
    C_ = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
        pu.covariance.data(), static_cast<Eigen::Index>(n_), static_cast<Eigen::Index>(n_));
    const auto num = p.tf.num().descending(), den = p.tf.den().descending();
    for (std::size_t k = 0; k < n_; ++k) {
      const auto& c = pu.parameters[k];
      const double theta = (c.numerator ? num : den)[c.index];
      steps_.push_back(1e-6 * std::max(std::abs(theta), std::sqrt(C_(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(k)))));
    }
    const auto es = loopsmith::detail::dense::symmetric_eigen(C_);
    A_ = es.vectors;
    for (Eigen::Index j = 0; j < A_.cols(); ++j) A_.col(j) *= std::sqrt(std::max(0.0, es.values(j)));
    stream_ = seed * 0x100000001B3ULL + splitmix(plant_index);
  }
  std::size_t size() const { return n_; }
  const Eigen::MatrixXd& covariance() const { return C_; }
  double step(std::size_t k) const { return steps_[k]; }
  /// Component k of the covariance's principal axis j, scaled by its deviation (A's column j).
  double axis(std::size_t k, std::size_t j) const {
    return A_(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(j));
  }
  /// The plant's transfer function with its coefficients moved by delta.
  lti::TransferFunction moved_tf(const std::vector<double>& delta) const { return model::perturbed(p_, delta.data()); }
  /// The same coefficients, ascending, into num and den (model::perturbed_coefficients).
  void moved_coefficients(const std::vector<double>& delta, std::vector<double>& num, std::vector<double>& den) const {
    model::perturbed_coefficients(p_, delta.data(), num, den);
  }

  /// The plant with its coefficients moved by delta.
  model::Plant moved(const std::vector<double>& delta) const {
    model::Plant q = p_;
    q.tf = moved_tf(delta);
    return q;
  }
  /// Sample i's move (its own generator: the same on any number of threads); returns |x|^2, the
  /// move's standardized squared distance.
  double draw(std::size_t i, std::vector<double>& delta) const {
    SplitMix rng{splitmix(stream_ + i)};
    std::normal_distribution<double> nd;
    x_.resize(n_);  // (thread_local: no allocation a sample)
    for (double& v : x_) v = nd(rng);
    delta.assign(n_, 0.0);
    for (std::size_t j = 0; j < n_; ++j)
      for (std::size_t k = 0; k < n_; ++k) delta[j] += A_(static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(k)) * x_[k];
    double r2 = 0.0;
    for (double v : x_) r2 += v * v;
    return r2;
  }
  /// Coefficient k's central differences: the plant moved by +step and -step.
  std::pair<model::Plant, model::Plant> pair(std::size_t k) const {
    std::vector<double> dp(n_, 0.0), dn(n_, 0.0);
    dp[k] = steps_[k], dn[k] = -steps_[k];
    return {moved(dp), moved(dn)};
  }

 private:
  const model::Plant& p_;
  std::size_t n_ = 0;
  Eigen::MatrixXd C_, A_;
  std::vector<double> steps_;
  std::uint64_t stream_ = 0;
  static thread_local std::vector<double> x_;
};
thread_local std::vector<double> ParameterCloud::x_;

// The interval of a figure from its cloud's quantiles, compared with the first-order one when
// both apply (smooth: no event in the cloud).
// (v is reordered: its quantiles are found by selection.)
void cloud_interval(FigureInterval& f, std::vector<double>& v, double q_lo, double q_hi, bool first_defined, bool smooth) {
  f.mc_lo = quantile(v, q_lo);
  f.mc_hi = quantile(v, q_hi);
  f.compared = smooth && first_defined && std::isfinite(f.value) && std::isfinite(f.mc_lo) && std::isfinite(f.mc_hi) &&
               f.stddev > 0.0;
  if (f.compared) {
    const double w1 = f.first_hi - f.first_lo, w2 = f.mc_hi - f.mc_lo;
    f.agree = std::abs(w1 - w2) <= 0.1 * std::max(w1, w2);
  }
}

void first_order_interval(FigureInterval& f, const Eigen::VectorXd& grad, const Eigen::MatrixXd& C, double z, bool defined) {
  if (!defined || !std::isfinite(f.value)) return;
  f.stddev = std::sqrt(std::max(0.0, grad.dot(C * grad)));
  f.first_lo = f.value - z * f.stddev;
  f.first_hi = f.value + z * f.stddev;
}

// Two exact routes to one sample's figures disagree: not a sample that fails, the whole analysis.
struct RoutesDisagree : NumericalError {
  using NumericalError::NumericalError;
};

// Sample i's draw: the moved coefficients alone (the fast route needs no more), or the whole
// plant, made when asked.
class SampleDraw {
 public:
  SampleDraw(const ParameterCloud& cloud, const std::vector<double>& delta) : cloud_(cloud), delta_(delta) {}
  void coefficients(std::vector<double>& num, std::vector<double>& den) const { cloud_.moved_coefficients(delta_, num, den); }
  model::Plant plant() const { return cloud_.moved(delta_); }

 private:
  const ParameterCloud& cloud_;
  const std::vector<double>& delta_;
};

// Calls judge(i, draw) for every sample of the cloud on the cores; a sample whose loop cannot be
// made (an Error) is left as judge found it: failing.
template <class Judge>
void for_each_sample(const ParameterCloud& cloud, long samples, Judge&& judge) {
  detail::parallel_for(static_cast<std::size_t>(samples), [&](std::size_t begin, std::size_t end) {
    std::vector<double> delta;
    for (std::size_t i = begin; i < end; ++i) {
      cloud.draw(i, delta);
      try {
        judge(i, SampleDraw(cloud, delta));
      } catch (const RoutesDisagree&) {
        throw;
      } catch (const Error&) {
        // a coefficient vector the loop cannot be made of: counted as failing
      }
    }
  }, 256);
}

// The loop options of a drive or limit-cycle analysis, for the loop LoopMaker makes.
NicholsOptions loop_options(double sample_rate_hz, const std::optional<model::DiscreteCompensator>& discrete,
                            double loop_delay_s) {
  NicholsOptions no;
  no.sample_rate_hz = sample_rate_hz;
  no.discrete = discrete;
  no.loop_delay_s = loop_delay_s;
  return no;
}

// A figure known exactly (no uncertainty yet): every bound at its value.
void set_exact(FigureInterval& f, double value) {
  f = FigureInterval{};
  f.value = f.first_lo = f.first_hi = f.mc_lo = f.mc_hi = value;
}

// A sample's verdict beside its figures (kept in vectors of their own, written by the threads).
struct Sample {
  bool ok = false, stable = false;
  std::uint32_t n_gain = 0, n_phase = 0;  // crossings (a delayed loop's phase crossings are many)
};

// Why two margins of one loop differ (the fast route against margins()), or empty: the same
// verdict and crossings, each figure the same infinity or within 1e-6 (dB, deg; relative for the
// delay margin and the frequencies).
std::string margins_differ(const lti::Margins& a, const lti::Margins& b) {
  auto same = [](double x, double y, double tol) { return x == y || std::abs(x - y) <= tol; };
  auto same_rel = [&](double x, double y) { return same(x, y, 1e-6 * std::max(std::abs(x), std::abs(y))); };
  if (a.closed_loop_stable != b.closed_loop_stable)
    return fmt::format("stability: {} against {}", a.closed_loop_stable, b.closed_loop_stable);
  if (a.gain_crossings.size() != b.gain_crossings.size() || a.phase_crossings.size() != b.phase_crossings.size())
    return fmt::format("crossings: {} gain and {} phase against {} and {}", a.gain_crossings.size(),
                       a.phase_crossings.size(), b.gain_crossings.size(), b.phase_crossings.size());
  for (std::size_t i = 0; i < a.gain_crossings.size(); ++i)
    if (!same_rel(a.gain_crossings[i].w_rad_s, b.gain_crossings[i].w_rad_s))
      return fmt::format("gain crossover {} rad/s against {}", a.gain_crossings[i].w_rad_s, b.gain_crossings[i].w_rad_s);
  for (std::size_t i = 0; i < a.phase_crossings.size(); ++i)
    if (!same_rel(a.phase_crossings[i].w_rad_s, b.phase_crossings[i].w_rad_s))
      return fmt::format("phase crossover {} rad/s against {}", a.phase_crossings[i].w_rad_s, b.phase_crossings[i].w_rad_s);
  if (!same(a.gain_margin_db, b.gain_margin_db, 1e-6)) return fmt::format("GM {} dB against {}", a.gain_margin_db, b.gain_margin_db);
  if (!same(a.phase_margin_deg, b.phase_margin_deg, 1e-6))
    return fmt::format("PM {} deg against {}", a.phase_margin_deg, b.phase_margin_deg);
  if (!same(a.ms_db, b.ms_db, 1e-6)) return fmt::format("Ms {} dB against {}", a.ms_db, b.ms_db);
  if (!same_rel(a.delay_margin_s, b.delay_margin_s))
    return fmt::format("delay margin {} s against {}", a.delay_margin_s, b.delay_margin_s);
  return {};
}

// The Monte Carlo's fast route: where the loop is continuous and delay-free (and of degree up to
// 12), each sample's margins come from its expanded polynomials (lti::polynomial_margins: the
// compensator's expansion made once on the nominal loop's scale, the plant's from its moved
// coefficients), without roots, eigenvalues or the grid. Both routes are exact; they are checked
// against each other in the tool, on the nominal loop and on every 256th sample (and margins()
// answers any sample the fast route declines): a disagreement is a NumericalError, never a
// silent choice.
class FastMargins {
 public:
  /// Sample i is checked against margins() when this says so: every 256th of the first 65,536,
  /// then every 4,096th (a million-sample cloud checks 485 of its loops).
  static bool checked(std::size_t i) { return i % 256 == 0 && (i < 65536 || i % 4096 == 0); }

  FastMargins(const lti::TransferFunction* comp, const NicholsOptions& opt, const model::Plant& p, const lti::Zpk& loop0,
              const lti::Margins& m0, bool wanted) {
    if (!wanted || opt.sample_rate_hz > 0.0 || opt.discrete || opt.loop_delay_s > 0.0 || p.delay_s > 0.0 || loop0.degree() > 12 ||
        loop0.is_zero())
      return;
    series_.emplace(comp, lti::expand(loop0).scale);
    lti::Margins m;
    if (!margins(p.tf.num().ascending(), p.tf.den().ascending(), m)) return;
    const std::string why = margins_differ(m, m0);
    if (!why.empty())
      throw NumericalError(fmt::format("{}: the loop's margins from its polynomials disagree with its factored form's: {}",
                                       p.name, why));
    usable_ = true;
  }
  bool usable() const { return usable_; }
  /// The loop's margins from the plant's coefficients (ascending) into out; false where declined.
  bool margins(const std::vector<double>& num, const std::vector<double>& den, lti::Margins& out) const {
    return (*series_)(num, den, out);
  }

 private:
  bool usable_ = false;
  std::optional<lti::SeriesMargins> series_;
};

}  // namespace

void UncertaintyOptions::validate() const {
  if (!(confidence > 0.0 && confidence < 1.0))
    throw UsageError(fmt::format("`UncertaintyOptions::confidence` {} must be a probability in (0, 1)", confidence));
  if (samples < 100 || samples > 100000000)
    throw UsageError(fmt::format("`UncertaintyOptions::samples` {} must be 100 to 1e8", samples));
}

double two_sided_z(double p) {
  // P(|X| <= z) = erf(z / sqrt 2): bisection to the last bit.
  double lo = 0.0, hi = 40.0;
  for (int it = 0; it < 200 && hi - lo > 1e-15 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    (std::erf(mid / std::numbers::sqrt2) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

namespace {
// The normal quantile and the cloud's quantile levels of the options' confidence (validated).
struct Levels {
  double z, q_lo, q_hi;
};
Levels levels(const UncertaintyOptions& u) {
  u.validate();
  return {two_sided_z(u.confidence), 0.5 * (1.0 - u.confidence), 0.5 * (1.0 + u.confidence)};
}
}  // namespace

UncertaintyResult analyze_uncertainty(const std::vector<model::Plant>& plants, const lti::TransferFunction* comp,
                                      const NicholsOptions& opt, const UncertaintyOptions& u) {
  const LoopMaker make_loop(comp, opt);
  UncertaintyResult res;
  res.confidence = u.confidence;
  res.samples = u.samples;
  const Levels lv = levels(u);  // (clang 14 cannot capture structured bindings)
  const double z = lv.z, q_lo = lv.q_lo, q_hi = lv.q_hi;
  for (std::size_t pi = 0; pi < plants.size(); ++pi) {
    const model::Plant& p = plants[pi];
    LoopUncertainty lu;
    lu.name = p.name;
    const lti::Zpk loop0 = make_loop(p);
    const lti::Margins m0 = lti::margins(loop0);
    set_exact(lu.gm_db, m0.gain_margin_db);
    set_exact(lu.pm_deg, m0.phase_margin_deg);
    set_exact(lu.dm_s, m0.delay_margin_s);
    set_exact(lu.ms_db, m0.ms_db);
    if (!p.uncertainty) {
      lu.why_not = p.uncertainty_refused;
      res.loops.push_back(std::move(lu));
      continue;
    }
    lu.uncertain = true;
    const ParameterCloud cloud_of(p, u.seed, pi);
    const std::size_t n = cloud_of.size();
    const Eigen::MatrixXd& C = cloud_of.covariance();
    const double wc = m0.w_gain_crossover_rad_s, wp = m0.w_phase_crossover_rad_s, wm = m0.w_ms_rad_s;
    Eigen::VectorXd d_pm = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n)), d_gm = d_pm, d_dm = d_pm, d_ms = d_pm;
    auto g_w = [&](double w) {  // d ln L / dw on the nominal loop
      const double h = 1e-6 * w;
      return (loop0.at(w + h) - loop0.at(w - h)) / (2.0 * h * loop0.at(w));
    };
    const bool has_c = std::isfinite(wc), has_p = std::isfinite(wp), has_m = std::isfinite(wm);
    const cd gw_c = has_c ? g_w(wc) : cd{}, gw_p = has_p ? g_w(wp) : cd{};
    for (std::size_t k = 0; k < n; ++k) {
      const double h = cloud_of.step(k);
      const auto [pp, pn] = cloud_of.pair(k);
      const lti::Zpk lp = make_loop(pp), ln = make_loop(pn);
      auto g_theta = [&](double w) { return (lp.at(w) - ln.at(w)) / (2.0 * h * loop0.at(w)); };
      const auto K = static_cast<Eigen::Index>(k);
      if (has_c) {
        const cd gt = g_theta(wc);
        const double dwc = -gt.real() / gw_c.real();
        d_pm(K) = (gt.imag() + gw_c.imag() * dwc) * kDegPerRad;
        const double pm_rad = m0.phase_margin_deg / kDegPerRad;
        d_dm(K) = (d_pm(K) / kDegPerRad) / wc - pm_rad * dwc / (wc * wc);
      }
      if (has_p) {
        const cd gt = g_theta(wp);
        const double dwp = -gt.imag() / gw_p.imag();
        d_gm(K) = -kDbPerNeper * (gt.real() + gw_p.real() * dwp);
      }
      if (has_m) {
        const cd L = loop0.at(wm);
        d_ms(K) = -kDbPerNeper * (L / (1.0 + L) * g_theta(wm)).real();
      }
    }
    auto first_order = [&](FigureInterval& f, const Eigen::VectorXd& grad, bool defined) {
      first_order_interval(f, grad, C, z, defined);
    };
    first_order(lu.pm_deg, d_pm, has_c);
    first_order(lu.dm_s, d_dm, has_c && m0.delay_margin_s > 0.0);
    first_order(lu.gm_db, d_gm, has_p);
    first_order(lu.ms_db, d_ms, has_m);

    if (u.first_order_only) {
      for (auto* f : {&lu.gm_db, &lu.pm_deg, &lu.dm_s, &lu.ms_db}) f->mc_lo = f->first_lo, f->mc_hi = f->first_hi;
      res.loops.push_back(std::move(lu));
      continue;
    }
    // Monte Carlo: every sample's loop judged as the nominal one is.
    const auto n_samples = static_cast<std::size_t>(u.samples);
    std::vector<Sample> cloud(n_samples);
    // Each sample's figures, the worst each can take unless its loop is judged stable.
    std::vector<double> gm(n_samples, -kInf), pm(n_samples, -kInf), dm(n_samples, 0.0), ms(n_samples, kInf);
    const FastMargins fast(comp, opt, p, loop0, m0, u.fast_route);
    for_each_sample(cloud_of, u.samples, [&](std::size_t i, const SampleDraw& draw) {
      // (a thread's buffers, reused from sample to sample: the fast route allocates nothing)
      thread_local std::vector<double> num, den;
      thread_local lti::Margins quick_m;
      bool quick = false;
      if (fast.usable()) {
        draw.coefficients(num, den);
        quick = fast.margins(num, den, quick_m);
      }
      const bool check = quick && FastMargins::checked(i);
      lti::Margins full;
      if (!quick || check) full = lti::margins(make_loop(draw.plant()));
      const lti::Margins& m = quick && !check ? quick_m : full;
      if (check && m.verified) {
        const std::string why = margins_differ(quick_m, m);
        if (!why.empty())
          throw RoutesDisagree(fmt::format("{}: sample {} of the cloud: the loop's margins from its polynomials disagree "
                                           "with its factored form's: {}",
                                           p.name, i, why));
      }
      if (!m.verified) return;
      Sample& s = cloud[i];
      s.ok = true;
      s.stable = m.closed_loop_stable;
      s.n_gain = static_cast<std::uint32_t>(m.gain_crossings.size());
      s.n_phase = static_cast<std::uint32_t>(m.phase_crossings.size());
      if (s.stable) gm[i] = m.gain_margin_db, pm[i] = m.phase_margin_deg, dm[i] = m.delay_margin_s, ms[i] = m.ms_db;
    });
    long more_gain = 0, fewer_gain = 0, more_phase = 0, fewer_phase = 0;
    const std::size_t g0 = m0.gain_crossings.size(), p0 = m0.phase_crossings.size();
    for (const Sample& s : cloud) {
      ++lu.samples;
      if (!s.ok) ++lu.failed;
      if (s.ok && !s.stable) ++lu.unstable;
      if (!s.ok || !s.stable) continue;  // (its figures are the worst: it fails every margin)
      if (s.n_gain != g0 || s.n_phase != p0) ++lu.crossings_changed;
      more_gain += s.n_gain > g0;
      fewer_gain += s.n_gain < g0;
      more_phase += s.n_phase > p0;
      fewer_phase += s.n_phase < p0;
    }
    const double N = static_cast<double>(lu.samples);
    auto share = [&](long k) { return 100.0 * static_cast<double>(k) / N; };
    if (lu.unstable) lu.events.push_back(fmt::format("the closed loop is unstable in {:.3g} % of the cloud", share(lu.unstable)));
    if (lu.failed) lu.events.push_back(fmt::format("{:.3g} % of the cloud gives no loop to judge", share(lu.failed)));
    if (more_gain) lu.events.push_back(fmt::format("another gain crossover appears in {:.3g} % of the cloud", share(more_gain)));
    if (fewer_gain) lu.events.push_back(fmt::format("a gain crossover disappears in {:.3g} % of the cloud", share(fewer_gain)));
    if (more_phase) lu.events.push_back(fmt::format("another phase crossover appears in {:.3g} % of the cloud", share(more_phase)));
    if (fewer_phase) lu.events.push_back(fmt::format("a phase crossover disappears in {:.3g} % of the cloud", share(fewer_phase)));
    const bool smooth = lu.events.empty();
    // (the clouds kept are reordered by the quantiles' selection: only shares of them are read)
    lu.gm_cloud = std::move(gm), lu.pm_cloud = std::move(pm), lu.ms_cloud = std::move(ms);
    auto mc = [&](FigureInterval& f, std::vector<double>& v, bool first_defined) {
      cloud_interval(f, v, q_lo, q_hi, first_defined, smooth);
    };
    mc(lu.gm_db, lu.gm_cloud, has_p);
    mc(lu.pm_deg, lu.pm_cloud, has_c);
    mc(lu.dm_s, dm, has_c && m0.delay_margin_s > 0.0);
    mc(lu.ms_db, lu.ms_cloud, has_m);
    res.loops.push_back(std::move(lu));
  }
  return res;
}

DriveUncertaintyResult analyze_drive_uncertainty(const std::vector<model::Plant>& plants, const lti::TransferFunction& comp,
                                                 const DriveOptions& opt, const UncertaintyOptions& u) {
  opt.validate();
  const LoopMaker make_loop(&comp, loop_options(opt.sample_rate_hz, opt.discrete, opt.loop_delay_s));
  DriveUncertaintyResult res;
  res.confidence = u.confidence;
  res.samples = u.samples;
  const Levels lv = levels(u);  // (clang 14 cannot capture structured bindings)
  const double z = lv.z, q_lo = lv.q_lo, q_hi = lv.q_hi;
  for (std::size_t pi = 0; pi < plants.size(); ++pi) {
    const model::Plant& p = plants[pi];
    DriveUncertainty du;
    du.name = p.name;
    const DrivePeak d0 = drive_peak(comp, p, opt);
    FigureInterval& f = du.peak_counts;
    set_exact(f, d0.closed_loop_stable ? d0.peak_counts : kInf);
    if (!p.uncertainty) {
      du.why_not = p.uncertainty_refused;
      res.plants.push_back(std::move(du));
      continue;
    }
    du.uncertain = true;
    const ParameterCloud cloud_of(p, u.seed, pi);
    const std::size_t n = cloud_of.size();
    const bool defined = d0.closed_loop_stable && std::isfinite(d0.peak_counts) && std::isfinite(d0.w_peak_rad_s) &&
                         d0.w_peak_rad_s > 0.0;
    if (defined) {
      const lti::Zpk loop0 = make_loop(p);
      const double w = d0.w_peak_rad_s;
      const cd L = loop0.at(w);
      Eigen::VectorXd grad(static_cast<Eigen::Index>(n));
      for (std::size_t k = 0; k < n; ++k) {
        const auto [pp, pn] = cloud_of.pair(k);
        const cd g_theta = (make_loop(pp).at(w) - make_loop(pn).at(w)) / (2.0 * cloud_of.step(k) * L);
        grad(static_cast<Eigen::Index>(k)) = -d0.peak_counts * (L / (1.0 + L) * g_theta).real();
      }
      first_order_interval(f, grad, cloud_of.covariance(), z, true);
    }
    DriveOptions so = opt;
    so.curves = false;
    std::vector<double> peaks(static_cast<std::size_t>(u.samples), kInf);
    std::vector<char> state(peaks.size(), 0);  // 0 failed, 1 unstable, 2 ok
    for_each_sample(cloud_of, u.samples, [&](std::size_t i, const SampleDraw& draw) {
      const DrivePeak d = drive_peak(comp, draw.plant(), so);
      if (!d.verified) return;
      state[i] = d.closed_loop_stable ? 2 : 1;
      if (d.closed_loop_stable) peaks[i] = d.peak_counts;
    });
    for (char c : state) {
      ++du.samples;
      du.failed += c == 0;
      du.unstable += c == 1;
    }
    const double N = static_cast<double>(du.samples);
    if (du.unstable) du.events.push_back(fmt::format("the closed loop is unstable in {:.3g} % of the cloud", 100.0 * du.unstable / N));
    if (du.failed) du.events.push_back(fmt::format("{:.3g} % of the cloud gives no loop to judge", 100.0 * du.failed / N));
    du.cloud = peaks;
    cloud_interval(f, peaks, q_lo, q_hi, defined, du.events.empty());
    res.plants.push_back(std::move(du));
  }
  return res;
}

std::vector<std::string> check_drive(const DriveUncertaintyResult& r, const DriveResult& nominal) {
  std::vector<std::string> fails;
  const double limit = nominal.options.limit_counts;
  const int pct = static_cast<int>(std::lround(100.0 * r.confidence));
  for (std::size_t i = 0; i < r.plants.size(); ++i) {
    const DriveUncertainty& d = r.plants[i];
    if (!d.uncertain) {
      DriveResult one = nominal;
      one.plants = {nominal.plants[i]};
      for (auto& f : analysis::check_drive(one)) fails.push_back(f + " (the plant has no uncertainty: exact)");
      continue;
    }
    if (!(d.peak_counts.upper() <= limit)) {
      long over = 0;
      for (double v : d.cloud) over += !(v <= limit);
      fails.push_back(fmt::format("{}: drive peak {} % upper bound {:.1f} counts > limit {:g} counts (P(peak > {:g}) = {:.3g})",
                                  d.name, pct, d.peak_counts.upper(), limit, limit,
                                  static_cast<double>(over) / static_cast<double>(std::max<std::size_t>(d.cloud.size(), 1))));
    }
  }
  return fails;
}

CycleUncertaintyResult analyze_cycle_uncertainty(const std::vector<model::Plant>& plants, const model::Compensator& comp,
                                                 const LimitCycleAnalysisOptions& o, const LimitCycleAnalysis& nominal,
                                                 const UncertaintyOptions& u) {
  const Levels lv = levels(u);
  const double z = lv.z, q_lo = lv.q_lo, q_hi = lv.q_hi;
  const LoopMaker make_loop(&comp.tf, loop_options(o.sample_rate_hz, o.discrete, o.loop_delay_s));
  CycleUncertaintyResult res;
  res.confidence = u.confidence;
  res.samples = u.samples;
  for (std::size_t ci = 0; ci < nominal.cases.size(); ++ci) {
    const LimitCycleCase& lc = nominal.cases[ci];
    const std::size_t pi = lc.plant_index;
    if (pi >= plants.size() || !lc.nonlinearity || plants[pi].name != lc.plant)
      throw UsageError("analyze_cycle_uncertainty: the nominal analysis is not of these plants");
    const model::Plant& p = plants[pi];
    const model::Nonlinearity& e = *lc.nonlinearity;
    for (std::size_t k = 0; k < lc.result.cycles.size(); ++k) {
      const LimitCycle& y0 = lc.result.cycles[k];
      CycleUncertainty cu;
      cu.case_index = ci;
      cu.cycle_index = k;
      FigureInterval& f = cu.amplitude_rad;
      set_exact(f, y0.amplitude_rad);
      if (!p.uncertainty) {
        cu.why_not = p.uncertainty_refused;
        res.cycles.push_back(std::move(cu));
        continue;
      }
      cu.uncertain = true;
      const ParameterCloud cloud_of(p, u.seed, pi);
      const std::size_t n = cloud_of.size();
      // First order: R = 1 + N(A) L(jw; theta) = 0; dR = R_a d ln A + R_w d ln w + N L g_theta d theta.
      const LoopFunction L0(make_loop(p));
      const double A = y0.amplitude_rad, w = y0.w_rad_s, h = 1e-6 * A;
      const double a0 = e.threshold() > 0.0 ? e.threshold() * (1.0 + 1e-7) : 1e-8;
      const cd N = model::describing_function(e, A);
      const cd dN = (model::describing_function(e, A + h) - model::describing_function(e, std::max(A - h, a0))) / (A + h - std::max(A - h, a0));
      const cd l = L0.at(w);
      const cd ra = A * dN * l, rw = w * N * L0.d_dw(w);
      const double det = ra.real() * rw.imag() - ra.imag() * rw.real();
      Eigen::VectorXd grad(static_cast<Eigen::Index>(n));
      for (std::size_t j = 0; j < n; ++j) {
        const auto [pp, pn] = cloud_of.pair(j);
        const cd rt = N * (make_loop(pp).at(w) - make_loop(pn).at(w)) / (2.0 * cloud_of.step(j));  // dR / d theta_j
        // [ra rw] [d ln A, d ln w]' = -rt, by Cramer in real and imaginary parts.
        const double dlnA = (-rt.real() * rw.imag() + rt.imag() * rw.real()) / det;
        grad(static_cast<Eigen::Index>(j)) = A * dlnA;
      }
      first_order_interval(f, grad, cloud_of.covariance(), z, std::isfinite(det) && det != 0.0);
      // Monte Carlo: each sample's cycle from the nominal one.
      std::vector<double> amps(static_cast<std::size_t>(u.samples), std::numeric_limits<double>::quiet_NaN());
      std::vector<char> flipped(amps.size(), 0);
      for_each_sample(cloud_of, u.samples, [&](std::size_t i, const SampleDraw& draw) {
        if (const auto c = refine_limit_cycle(e, LoopFunction(make_loop(draw.plant())), A, w)) {
          amps[i] = c->amplitude_rad;
          flipped[i] = c->stable != y0.stable;
        }
      });
      std::vector<double> found;
      for (std::size_t i = 0; i < amps.size(); ++i) {
        ++cu.samples;
        if (std::isnan(amps[i])) ++cu.lost;
        else found.push_back(amps[i]);
        cu.stability_flipped += flipped[i];
      }
      const double Ns = static_cast<double>(cu.samples);
      if (cu.lost)
        cu.events.push_back(fmt::format("the cycle is not found from the nominal one in {:.3g} % of the cloud (it "
                                        "disappears there, or moves past a Newton step)",
                                        100.0 * static_cast<double>(cu.lost) / Ns));
      if (cu.stability_flipped)
        cu.events.push_back(fmt::format("its stability changes in {:.3g} % of the cloud",
                                        100.0 * static_cast<double>(cu.stability_flipped) / Ns));
      // A lost cycle counts as the largest amplitude (the conservative side for the check).
      std::vector<double> all = found;
      all.resize(amps.size(), kInf);
      cu.cloud = amps;
      cloud_interval(f, all, q_lo, q_hi, true, cu.events.empty());
      res.cycles.push_back(std::move(cu));
    }
  }
  return res;
}

std::vector<std::string> check_limit_cycles(const CycleUncertaintyResult& r, const LimitCycleAnalysis& a, double max_a) {
  std::vector<std::string> fails;
  const int pct = static_cast<int>(std::lround(100.0 * r.confidence));
  for (const CycleUncertainty& cu : r.cycles) {
    const LimitCycleCase& c = a.cases[cu.case_index];
    const LimitCycle& y = c.result.cycles[cu.cycle_index];
    if (!y.stable) continue;
    const std::string who = c.ratio > 0 ? fmt::format("{}, ratio {:g}", c.plant, c.ratio) : fmt::format("{}, {}", c.plant, c.element);
    if (!cu.uncertain) {
      if (y.amplitude_rad > max_a)
        fails.push_back(fmt::format("{}: stable cycle of {:.6g} rad > {:g} rad (the plant has no uncertainty: exact)", who,
                                    y.amplitude_rad, max_a));
      continue;
    }
    if (!(cu.amplitude_rad.upper() <= max_a)) {
      long over = 0;
      for (double v : cu.cloud) over += !(v <= max_a);
      fails.push_back(fmt::format("{}: stable cycle's amplitude {} % upper bound {:.6g} rad > {:g} rad (P(A > {:g} rad) = {:.3g})",
                                  who, pct, cu.amplitude_rad.upper(), max_a, max_a,
                                  static_cast<double>(over) / static_cast<double>(std::max<std::size_t>(cu.cloud.size(), 1))));
    }
  }
  return fails;
}

std::vector<std::string> check_requirements(const UncertaintyResult& r, const NicholsResult& nominal, const Requirements& req) {
  std::vector<std::string> fails;
  const int pct = static_cast<int>(std::lround(100.0 * r.confidence));
  for (std::size_t i = 0; i < r.loops.size(); ++i) {
    const LoopUncertainty& l = r.loops[i];
    if (!l.uncertain) {
      NicholsResult one;
      one.loops = {nominal.loops[i]};
      for (auto& f : analysis::check_requirements(one, req)) fails.push_back(f + " (the plant has no uncertainty: exact)");
      continue;
    }
    auto share = [&](const std::vector<double>& cloud, auto failing) {
      long k = 0;
      for (double v : cloud) k += failing(v);
      return static_cast<double>(k) / static_cast<double>(std::max<std::size_t>(cloud.size(), 1));
    };
    if (req.gm_db && !(l.gm_db.lower() >= *req.gm_db))
      fails.push_back(fmt::format("{}: gain margin {} % lower bound {:.3f} dB < required {:g} dB (P(GM < {:g} dB) = {:.3g})",
                                  l.name, pct, l.gm_db.lower(), *req.gm_db, *req.gm_db,
                                  share(l.gm_cloud, [&](double v) { return !(v >= *req.gm_db); })));
    if (req.pm_deg && !(l.pm_deg.lower() >= *req.pm_deg))
      fails.push_back(fmt::format("{}: phase margin {} % lower bound {:.3f} deg < required {:g} deg (P(PM < {:g} deg) = {:.3g})",
                                  l.name, pct, l.pm_deg.lower(), *req.pm_deg, *req.pm_deg,
                                  share(l.pm_cloud, [&](double v) { return !(v >= *req.pm_deg); })));
    if (req.ms_db && !(l.ms_db.upper() <= *req.ms_db))
      fails.push_back(fmt::format("{}: peak sensitivity {} % upper bound {:.3f} dB > allowed {:g} dB (P(Ms > {:g} dB) = {:.3g})",
                                  l.name, pct, l.ms_db.upper(), *req.ms_db, *req.ms_db,
                                  share(l.ms_cloud, [&](double v) { return !(v <= *req.ms_db); })));
  }
  return fails;
}

namespace {

// Indices of the points on the convex hull (Andrew's monotone chain), counterclockwise.
std::vector<std::size_t> convex_hull(const std::vector<std::pair<double, double>>& pts) {
  std::vector<std::size_t> idx(pts.size());
  for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = i;
  std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return pts[a] < pts[b]; });
  if (idx.size() < 3) return idx;
  auto cross = [&](std::size_t o, std::size_t a, std::size_t b) {
    return (pts[a].first - pts[o].first) * (pts[b].second - pts[o].second) -
           (pts[a].second - pts[o].second) * (pts[b].first - pts[o].first);
  };
  std::vector<std::size_t> h(2 * idx.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < idx.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], idx[i]) <= 0.0) --k;
    h[k++] = idx[i];
  }
  for (std::size_t i = idx.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cross(h[k - 2], h[k - 1], idx[i]) <= 0.0) --k;
    h[k++] = idx[i];
  }
  h.resize(k - 1);
  return h;
}

// The squared radius of the cloud's region of probability `confidence`: the confidence-quantile of
// |x|^2 over its first n draws (each draw's |x|^2 into *r2).
double region_radius2(const ParameterCloud& cloud, std::size_t n, double confidence, std::vector<double>* r2) {
  r2->resize(n);
  std::vector<double> delta;
  for (std::size_t i = 0; i < n; ++i) (*r2)[i] = cloud.draw(i, delta);
  std::vector<double> sorted = *r2;
  return quantile(sorted, confidence);
}

}  // namespace

std::vector<model::Plant> region_axis_plants(const std::vector<model::Plant>& plants, const UncertaintyOptions& u) {
  u.validate();
  std::vector<model::Plant> out;
  for (std::size_t pi = 0; pi < plants.size(); ++pi) {
    const model::Plant& p = plants[pi];
    if (!p.uncertainty) continue;
    const ParameterCloud cloud(p, u.seed, pi);
    std::vector<double> r2;
    const double r = std::sqrt(region_radius2(cloud, static_cast<std::size_t>(u.samples), u.confidence, &r2));
    for (std::size_t j = 0; j < cloud.size(); ++j)
      for (const double sign : {1.0, -1.0}) {
        std::vector<double> delta(cloud.size());
        for (std::size_t k = 0; k < cloud.size(); ++k) delta[k] = sign * r * cloud.axis(k, j);
        model::Plant q = cloud.moved(delta);
        q.uncertainty.reset();
        q.name = fmt::format("{} ({:g} % region, axis {}{})", p.name, 100.0 * u.confidence, j + 1, sign > 0 ? "+" : "-");
        out.push_back(std::move(q));
      }
  }
  return out;
}

QftCloud qft_cloud(const std::vector<model::Plant>& plants, const QftOptions& qo, const UncertaintyOptions& u) {
  u.validate();
  QftCloud c;
  c.confidence = u.confidence;
  c.hull.resize(qo.w_design_rad_s.size());
  for (std::size_t pi = 0; pi < plants.size(); ++pi) {
    const model::Plant& p = plants[pi];
    if (!p.uncertainty) continue;
    const ParameterCloud cloud(p, u.seed, pi);
    // Every draw's distance, then the region: those within its confidence-quantile.
    const auto n = static_cast<std::size_t>(u.samples);
    std::vector<double> r2;
    const double limit = region_radius2(cloud, n, u.confidence, &r2);
    std::vector<double> delta;
    const std::size_t first = c.region.size();
    for (std::size_t i = 0; i < n; ++i) {
      if (!(r2[i] <= limit)) continue;
      cloud.draw(i, delta);
      model::Plant q = cloud.moved(delta);
      q.uncertainty.reset();
      q.name = fmt::format("{} (sample {})", p.name, i);
      c.region.push_back(std::move(q));
    }
    // Each frequency's hull of the region's points (arg and dB of P relative to the nominal plant).
    for (std::size_t k = 0; k < qo.w_design_rad_s.size(); ++k) {
      const double w = qo.w_design_rad_s[k];
      const std::complex<double> p0 = p.at(w);
      std::vector<std::pair<double, double>> pts;
      for (std::size_t i = first; i < c.region.size(); ++i) {
        const std::complex<double> ratio = c.region[i].at(w) / p0;
        pts.emplace_back(std::arg(ratio) * kDegPerRad, kDbPerNeper * std::log(std::abs(ratio)));
      }
      for (std::size_t h : convex_hull(pts)) c.hull[k].push_back(first + h);
    }
  }
  return c;
}

}  // namespace loopsmith::analysis
