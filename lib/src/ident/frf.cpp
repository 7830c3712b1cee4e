#include "loopsmith/ident/frf.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <optional>
#include <fmt/format.h>
#include <numbers>
#include <unsupported/Eigen/FFT>

#include "loopsmith/error.hpp"

namespace loopsmith::ident {

using model::FrequencyResponse;
using model::Signals;
namespace {
using cd = std::complex<double>;

// --- stepped sine ---------------------------------------------------------------------------

struct Step {
  std::size_t begin = 0, end = 0;  // samples [begin, end)
  double w = 0.0;
  bool exact = false;  // w from a column
  // Trend of the half periods across the step, relative: |slope| (halves - 1) / mean. A step of
  // a stepped sine holds one frequency (drift ~1e-3 from the crossings' interpolation); a run of
  // a chirp's half periods grows until it breaks the tolerance, so its drift is near it.
  double drift = 0.0;
};

std::vector<double> zero_crossings(const std::vector<double>& t, const std::vector<double>& x) {
  std::vector<double> c;
  std::size_t last = x.size();
  for (std::size_t k = 0; k < x.size(); ++k) {
    if (x[k] == 0.0) continue;
    if (last < x.size() && (x[k] > 0.0) != (x[last] > 0.0))
      c.push_back(t[last] + (t[k] - t[last]) * x[last] / (x[last] - x[k]));
    last = k;
  }
  return c;
}

std::vector<Step> find_steps(const Signals& s, const SteppedSineAnalysisOptions& o) {
  std::vector<Step> steps;
  const auto& t = s.t;
  const std::size_t N = t.size();
  auto index_at = [&](double time) {
    return static_cast<std::size_t>(std::lower_bound(t.begin(), t.end(), time) - t.begin());
  };
  if (!s.w_step.empty()) {
    std::size_t a = 0;
    for (std::size_t k = 1; k <= N; ++k)
      if (k == N || s.w_step[k] != s.w_step[a]) {
        const double w = s.w_step[a];
        if (w > 0.0 && static_cast<double>(k - a) * s.sample_time_s * w >= 2.0 * std::numbers::pi * o.min_cycles)
          steps.push_back({a, k, w, true});
        a = k;
      }
    return steps;
  }
  const auto& x = s.closed_loop() ? s.r : s.u;
  const auto c = zero_crossings(t, x);
  std::size_t i = 0;
  while (i + 1 < c.size()) {
    double ref = c[i + 1] - c[i];
    std::size_t j = i + 1;
    double sum = ref;
    while (j + 1 < c.size()) {
      const double h = c[j + 1] - c[j];
      if (std::abs(h - ref) > o.tolerance * ref) break;
      sum += h;
      ++j;
      ref = sum / static_cast<double>(j - i);
    }
    const auto halves = static_cast<double>(j - i);
    if (halves >= 2.0 * o.min_cycles) {
      const double w = std::numbers::pi * halves / (c[j] - c[i]);
      // Least-squares slope of the half periods h_m = c[m+1] - c[m] against m.
      const double mid = 0.5 * static_cast<double>(j - i - 1);
      double shk = 0.0, skk = 0.0;
      for (std::size_t m = i; m < j; ++m) {
        const double km = static_cast<double>(m - i) - mid;
        shk += (c[m + 1] - c[m]) * km;
        skk += km * km;
      }
      const double mean = (c[j] - c[i]) / halves;
      const double drift = skk > 0.0 ? std::abs(shk / skk) * (halves - 1.0) / mean : 0.0;
      steps.push_back({index_at(c[i]), index_at(c[j]), w, false, drift});
    }
    i = j;
  }
  return steps;
}

// Least squares of v on [sin w t', cos w t', 1, t'] over samples [a, b), t' = t - tm.
struct SineFit {
  cd phasor;          // c_s + j c_c
  double residual_variance = 0.0;
  double n = 0.0;     // samples
  // var of ln X, per component: 2 s^2 / (n |X|^2).
  double log_variance() const { return 2.0 * residual_variance / (std::max(n, 1.0) * std::norm(phasor)); }
};

class SineRegression {
 public:
  SineRegression(const std::vector<double>& t, std::size_t a, std::size_t b, double w) : a_(a), b_(b) {
    const std::size_t n = b - a;
    tm_ = 0.5 * (t[a] + t[b - 1]);
    const double half = std::max(0.5 * (t[b - 1] - t[a]), 1e-12);
    sin_.resize(n);
    cos_.resize(n);
    tt_.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      // Exact every 256 samples, rotated in between (fast and to ~1e-14).
      const double tk = t[a + k] - tm_;
      if (k % 256 == 0) {
        rot_ = cd(std::cos(w * tk), std::sin(w * tk));
        if (k + 1 < n) step_ = cd(std::cos(w * (t[a + k + 1] - t[a + k])), std::sin(w * (t[a + k + 1] - t[a + k])));
      } else {
        rot_ *= step_;
      }
      sin_[k] = rot_.imag();
      cos_[k] = rot_.real();
      tt_[k] = tk / half;
    }
    Eigen::Matrix4d G = Eigen::Matrix4d::Zero();
    for (std::size_t k = 0; k < n; ++k) {
      const Eigen::Vector4d p(sin_[k], cos_[k], 1.0, tt_[k]);
      G.noalias() += p * p.transpose();
    }
    ldlt_.compute(G);
  }
  SineFit fit(const std::vector<double>& v) const {
    Eigen::Vector4d g = Eigen::Vector4d::Zero();
    double vv = 0.0;
    const double v0 = v[a_];
    for (std::size_t k = 0; k < b_ - a_; ++k) {
      const double x = v[a_ + k] - v0;  // shifted: keeps sum of squares free of cancellation
      g += x * Eigen::Vector4d(sin_[k], cos_[k], 1.0, tt_[k]);
      vv += x * x;
    }
    const Eigen::Vector4d c = ldlt_.solve(g);
    const double n = static_cast<double>(b_ - a_);
    SineFit f;
    f.phasor = cd(c[0], c[1]);
    f.residual_variance = std::max(vv - c.dot(g), 0.0) / std::max(n - 4.0, 1.0);
    f.n = n;
    return f;
  }

 private:
  std::size_t a_, b_;
  double tm_ = 0.0;
  cd rot_, step_;
  std::vector<double> sin_, cos_, tt_;
  Eigen::LDLT<Eigen::Matrix4d> ldlt_;
};

// The output's noise and harmonic distortion over [a, b) at w (model::FrequencyResponse): least
// squares on a bias, a drift, the fundamental and the harmonics 2 to 5, each where it lands in
// the sampled signal (above Nyquist it aliases, as the rig's sampling folds it); a harmonic whose
// alias falls within two resolution widths of 0, of the fundamental or of an earlier harmonic's
// alias is left out. All relative to the fundamental's RMS; the distortion NaN with no harmonic.
struct Distortion {
  double noise_db, distortion_db, floor_db;
};
std::optional<Distortion> distortion_at(const std::vector<double>& t, const std::vector<double>& y, std::size_t a,
                                        std::size_t b, double w, double sample_time_s) {
  const double ws = 2.0 * std::numbers::pi / sample_time_s;
  const double resolution = 2.0 * 2.0 * std::numbers::pi / std::max(t[b - 1] - t[a], 1e-12);
  auto alias = [&](double f) { return std::abs(std::remainder(f, ws)); };
  std::vector<double> freqs{w};
  for (int h = 2; h <= 5; ++h) {
    const double fa = alias(h * w);
    bool apart = fa > resolution && std::abs(fa - alias(w)) > resolution;
    for (std::size_t k = 1; k < freqs.size(); ++k) apart = apart && std::abs(fa - alias(freqs[k])) > resolution;
    if (apart) freqs.push_back(h * w);
  }
  const auto K = static_cast<Eigen::Index>(freqs.size());
  const Eigen::Index p = 2 * K + 2;
  const std::size_t n = b - a;
  if (n <= static_cast<std::size_t>(p) + 8) return std::nullopt;
  const double tm = 0.5 * (t[a] + t[b - 1]), half = std::max(0.5 * (t[b - 1] - t[a]), 1e-12);
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(p, p);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(p), row(p);
  double yy = 0.0;
  const double y0 = y[a];
  for (std::size_t k = 0; k < n; ++k) {
    const double tk = t[a + k] - tm;
    row(0) = 1.0;
    row(1) = tk / half;
    for (Eigen::Index h = 0; h < K; ++h) {
      const double ph = freqs[static_cast<std::size_t>(h)] * tk;
      row(2 * h + 2) = std::sin(ph);
      row(2 * h + 3) = std::cos(ph);
    }
    const double v = y[a + k] - y0;
    G.noalias() += row * row.transpose();
    g += v * row;
    yy += v * v;
  }
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(G);
  if (ldlt.info() != Eigen::Success) return std::nullopt;
  const Eigen::VectorXd c = ldlt.solve(g);
  const double sigma2 = std::max(yy - c.dot(g), 0.0) / static_cast<double>(n - static_cast<std::size_t>(p));
  const Eigen::MatrixXd inv = ldlt.solve(Eigen::MatrixXd::Identity(p, p));
  const double fundamental = 0.5 * (c(2) * c(2) + c(3) * c(3));  // RMS^2
  if (!(fundamental > 0.0)) return std::nullopt;
  double harmonics = 0.0, floor = 0.0;
  for (Eigen::Index h = 1; h < K; ++h) {
    const Eigen::Index i = 2 * h + 2;
    harmonics += 0.5 * (c(i) * c(i) + c(i + 1) * c(i + 1));
    floor += 0.5 * sigma2 * (inv(i, i) + inv(i + 1, i + 1));  // what noise alone gives them, on average
  }
  auto db = [&](double power) { return 10.0 * std::log10(std::max(power, 1e-300) / fundamental); };
  const double none = std::numeric_limits<double>::quiet_NaN();
  return Distortion{db(sigma2), K >= 2 ? db(harmonics) : none, K >= 2 ? db(floor) : none};
}


double explained(const SineFit& f) {
  const double p = 0.5 * std::norm(f.phasor);
  return p > 0.0 ? p / (p + f.residual_variance) : 0.0;
}

// Frequency from the phase drift of x between the two halves of [a, b).
double refine_frequency(const std::vector<double>& t, const std::vector<double>& x, std::size_t a, std::size_t b,
                        double w) {
  const std::size_t mid = a + (b - a) / 2;
  if (mid - a < 8 || b - mid < 8) return w;
  for (int it = 0; it < 3; ++it) {
    // One time origin for both halves: phases comparable.
    const double tm = 0.5 * (t[a] + t[b - 1]);
    auto phase_of = [&](std::size_t p, std::size_t q) {
      double ss = 0, sc = 0, cc = 0, xs = 0, xc = 0, s1 = 0, c1 = 0, x1 = 0, n = 0;
      for (std::size_t k = p; k < q; ++k) {
        const double s = std::sin(w * (t[k] - tm)), c = std::cos(w * (t[k] - tm));
        ss += s * s, sc += s * c, cc += c * c, xs += x[k] * s, xc += x[k] * c;
        s1 += s, c1 += c, x1 += x[k], n += 1;
      }
      Eigen::Matrix3d G;
      G << ss, sc, s1, sc, cc, c1, s1, c1, n;
      const Eigen::Vector3d cf = G.ldlt().solve(Eigen::Vector3d(xs, xc, x1));
      return std::arg(cd(cf[0], cf[1]));
    };
    const double p1 = phase_of(a, mid), p2 = phase_of(mid, b);
    double dp = std::remainder(p2 - p1, 2.0 * std::numbers::pi);
    const double dt = 0.5 * (t[b - 1] - t[a]);
    const double dw = dp / dt;
    w += dw;
    if (std::abs(dw) < 1e-10 * w) break;
  }
  return w;
}

}  // namespace

bool looks_stepped(const Signals& s, const SteppedSineAnalysisOptions& o) {
  if (!s.w_step.empty()) return true;
  // Only steady steps count: a slow chirp is locally periodic too, and its runs of half periods
  // would otherwise cover the log (the bundled chirp was read as 33 steps).
  std::size_t covered = 0;
  for (const auto& st : find_steps(s, o))
    if (st.drift < 0.25 * o.tolerance) covered += st.end - st.begin;
  return static_cast<double>(covered) > 0.5 * static_cast<double>(s.t.size());
}

FrequencyResponse analyze_log(const Signals& s, const std::string& method, const SteppedSineAnalysisOptions& stepped,
                              const WelchOptions& welch) {
  if (method == "auto") return looks_stepped(s, stepped) ? analyze_stepped_sine(s, stepped) : analyze_welch(s, welch);
  if (method == "stepped") return analyze_stepped_sine(s, stepped);
  if (method == "welch") return analyze_welch(s, welch);
  throw UsageError(fmt::format("`LogAnalysis::method` {}: use auto, stepped or welch", method));
}

const char* to_string(LevelVerdict v) {
  switch (v) {
    case LevelVerdict::kLinear: return "linear within the scatter";
    case LevelVerdict::kHysteresis: return "hysteresis-type (phase lag, area)";
    case LevelVerdict::kAreaLess: return "area-less (gain change: deadzone/saturation)";
    case LevelVerdict::kQuantized: return "none: under 3 resolver counts, the quantizer dominates";
  }
  return "?";
}

std::optional<LevelDiagnosis> level_diagnosis(const FrequencyResponse& f) {
  if (f.level.size() != f.w_rad_s.size() || f.log_stddev.size() != f.w_rad_s.size() || f.level.empty()) return std::nullopt;
  const auto [lo, hi] = std::minmax_element(f.level.begin(), f.level.end());
  if (!(*hi > *lo)) return std::nullopt;
  LevelDiagnosis d;
  d.low_level = *lo;
  d.high_level = *hi;
  constexpr double kDb = 20.0 / std::numbers::ln10, kDeg = 180.0 / std::numbers::pi;
  for (std::size_t i = 0; i < f.w_rad_s.size(); ++i) {
    if (f.level[i] != d.low_level) continue;
    for (std::size_t j = 0; j < f.w_rad_s.size(); ++j) {
      if (f.level[j] != d.high_level || std::abs(f.w_rad_s[j] / f.w_rad_s[i] - 1.0) > 1e-3) continue;
      const cd ratio = f.h[j] / f.h[i];
      LevelChange c;
      c.w_rad_s = f.w_rad_s[i];
      c.gain_change_db = kDb * std::log(std::abs(ratio));
      c.phase_change_deg = kDeg * std::arg(ratio);
      const double sd = std::hypot(f.log_stddev[i], f.log_stddev[j]);  // of ln|H| and of the phase, each
      c.gain_scatter_db = kDb * sd;
      c.phase_scatter_deg = kDeg * sd;
      const bool phase = std::abs(c.phase_change_deg) > kLevelChangeSigmas * c.phase_scatter_deg;
      const bool gain = std::abs(c.gain_change_db) > kLevelChangeSigmas * c.gain_scatter_db;
      c.verdict = phase ? LevelVerdict::kHysteresis : gain ? LevelVerdict::kAreaLess : LevelVerdict::kLinear;
      if (f.output_quantum > 0.0 && std::abs(f.h[i]) * f.level[i] < 3.0 * f.output_quantum) c.verdict = LevelVerdict::kQuantized;
      d.points.push_back(c);
      break;
    }
  }
  return d;
}

double output_quantum(const std::vector<double>& y) {
  double q = std::numeric_limits<double>::infinity();
  for (std::size_t k = 1; k < y.size(); ++k) {
    const double d = std::abs(y[k] - y[k - 1]);
    if (d > 0.0) q = std::min(q, d);
  }
  if (!std::isfinite(q) || !(q > 1e-9)) return 0.0;
  std::size_t changes = 0, whole = 0;
  for (std::size_t k = 1; k < y.size(); ++k) {
    const double n = std::abs(y[k] - y[k - 1]) / q;
    if (n == 0.0) continue;
    ++changes;
    whole += std::abs(n - std::round(n)) < 1e-6 * std::max(1.0, n);
  }
  return changes > 0 && whole >= 0.99 * static_cast<double>(changes) ? q : 0.0;
}

std::vector<std::size_t> motionless_points(const FrequencyResponse& f) {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < f.w_rad_s.size(); ++i) {
    const bool no_scatter = !f.log_stddev.empty() && !std::isfinite(f.log_stddev[i]);
    const bool no_coherence = i < f.coherence.size() && !(f.coherence[i] > 0.0);
    if (!(std::abs(f.h[i]) > 0.0) || no_coherence || no_scatter) out.push_back(i);
  }
  return out;
}

std::vector<std::size_t> distorted_points(const FrequencyResponse& f) {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < f.distortion_db.size() && i < f.distortion_floor_db.size(); ++i)
    if (f.distortion_db[i] > f.distortion_floor_db[i] + kDistortionExcessDb) out.push_back(i);
  return out;
}

FrequencyResponse analyze_stepped_sine(const Signals& s, const SteppedSineAnalysisOptions& o) {
  if (!(o.discard_fraction >= 0.0 && o.discard_fraction < 0.95))
    throw UsageError(fmt::format("`SteppedSineAnalysisOptions::discard_fraction` {} must be in [0, 0.95)", o.discard_fraction));
  const auto steps = find_steps(s, o);
  if (steps.empty())
    throw InputError(s.source, 0,
                     fmt::format("no sine steps found (at least {} cycles at one frequency); is this a stepped sine?",
                                 o.min_cycles));
  FrequencyResponse f;
  f.sample_rate_hz = 1.0 / s.sample_time_s;
  f.method = "stepped-sine";
  f.source = s.source;
  const auto& x = s.closed_loop() ? s.r : s.u;
  for (const auto& st : steps) {
    const auto a = st.begin + static_cast<std::size_t>(o.discard_fraction * static_cast<double>(st.end - st.begin));
    if (st.end - a < 16) continue;
    const double w = st.exact ? st.w : refine_frequency(s.t, x, a, st.end, st.w);
    const SineRegression reg(s.t, a, st.end, w);
    const SineFit fu = reg.fit(s.u), fy = reg.fit(s.y);
    if (std::abs(fu.phasor) == 0.0) continue;
    f.w_rad_s.push_back(w);
    f.h.push_back(fy.phasor / fu.phasor);
    f.command_amplitude.push_back(std::abs(fu.phasor));
    f.coherence.push_back(explained(fu) * explained(fy));
    f.log_stddev.push_back(std::sqrt(fu.log_variance() + fy.log_variance()));
    const auto d = distortion_at(s.t, s.y, a, st.end, w, s.sample_time_s);
    f.noise_db.push_back(d ? d->noise_db : std::numeric_limits<double>::quiet_NaN());
    f.distortion_db.push_back(d ? d->distortion_db : std::numeric_limits<double>::quiet_NaN());
    f.distortion_floor_db.push_back(d ? d->floor_db : std::numeric_limits<double>::quiet_NaN());
  }
  if (f.w_rad_s.empty()) throw InputError(s.source, 0, "the sine steps are too short to analyze");
  // Repeated sweeps (the frequency starting over): each point's sweep level, the median command
  // amplitude of its sweep's steps.
  std::vector<std::size_t> sweep_of(f.w_rad_s.size(), 0);
  for (std::size_t i = 1; i < f.w_rad_s.size(); ++i)
    sweep_of[i] = sweep_of[i - 1] + (f.w_rad_s[i] < 0.9 * f.w_rad_s[i - 1] ? 1 : 0);
  if (sweep_of.back() > 0) {
    std::vector<double> level_of(sweep_of.back() + 1);
    for (std::size_t g = 0; g < level_of.size(); ++g) {
      std::vector<double> a;
      for (std::size_t i = 0; i < sweep_of.size(); ++i)
        if (sweep_of[i] == g) a.push_back(f.command_amplitude[i]);
      std::nth_element(a.begin(), a.begin() + static_cast<std::ptrdiff_t>(a.size() / 2), a.end());
      level_of[g] = a[a.size() / 2];
    }
    for (std::size_t i = 0; i < sweep_of.size(); ++i) f.level.push_back(level_of[sweep_of[i]]);
  }
  f.output_quantum = output_quantum(s.y);
  // Ascending frequency, for the file and the plot.
  std::vector<std::size_t> idx(f.w_rad_s.size());
  for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = i;
  std::stable_sort(idx.begin(), idx.end(), [&](auto i, auto j) { return f.w_rad_s[i] < f.w_rad_s[j]; });
  FrequencyResponse g = f;
  for (std::size_t i = 0; i < idx.size(); ++i) {
    g.w_rad_s[i] = f.w_rad_s[idx[i]];
    g.h[i] = f.h[idx[i]];
    g.coherence[i] = f.coherence[idx[i]];
    g.log_stddev[i] = f.log_stddev[idx[i]];
    g.noise_db[i] = f.noise_db[idx[i]];
    g.distortion_db[i] = f.distortion_db[idx[i]];
    g.distortion_floor_db[i] = f.distortion_floor_db[idx[i]];
    g.command_amplitude[i] = f.command_amplitude[idx[i]];
    if (!f.level.empty()) g.level[i] = f.level[idx[i]];
  }
  return g;
}

FrequencyResponse analyze_welch(const Signals& s, const WelchOptions& o) {
  const std::size_t N = s.t.size() - 1;  // first differences
  int L = o.segment;
  if (L == 0) {
    // The longest power of two that leaves >= 8 averages and spans at most 20 s (0.31 rad/s
    // resolution): longer logs buy more averages, not finer bins.
    L = 64;
    if (N < static_cast<std::size_t>(L))  // a flag the user never gave is not to blame
      throw InputError(s.source, 0,
                       fmt::format("the log is too short for a Welch estimate: {} samples after differencing, fewer "
                                   "than the automatic segment of {}",
                                   N, L));
    while (static_cast<double>(2 * L) <= 2.0 * static_cast<double>(N) / 9.0 && 2 * L * s.sample_time_s <= 20.0) L *= 2;
  }
  if (L < 16 || static_cast<std::size_t>(L) > N)
    throw UsageError(fmt::format("`WelchOptions::segment` {} must be between 16 and the log's {} samples", L, N));
  if (!(o.overlap >= 0.0 && o.overlap < 1.0)) throw UsageError(fmt::format("`WelchOptions::overlap` {} must be in [0, 1)", o.overlap));
  const auto hop = std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(L * (1.0 - o.overlap))));
  const bool closed = s.closed_loop();
  const auto& x = closed ? s.r : s.u;

  std::vector<double> win(static_cast<std::size_t>(L));
  for (int k = 0; k < L; ++k) win[static_cast<std::size_t>(k)] = 0.5 - 0.5 * std::cos(2.0 * std::numbers::pi * k / L);
  const std::size_t bins = static_cast<std::size_t>(L / 2);
  std::vector<double> Sxx(bins, 0.0), Sdd(bins, 0.0);
  std::vector<cd> Sxd(bins, 0.0), Sxu(bins, 0.0);
  Eigen::FFT<double> fft;
  std::vector<double> bx(static_cast<std::size_t>(L)), bd(bx.size()), bu(bx.size());
  std::vector<cd> X, D, U;
  std::size_t segments = 0;
  for (std::size_t a = 0; a + static_cast<std::size_t>(L) <= N; a += hop) {
    double mx = 0, md = 0, mu = 0;
    for (int k = 0; k < L; ++k) {
      const std::size_t i = a + static_cast<std::size_t>(k) + 1;
      mx += x[i], md += s.y[i] - s.y[i - 1], mu += s.u[i];
    }
    mx /= L, md /= L, mu /= L;
    for (int k = 0; k < L; ++k) {
      const std::size_t i = a + static_cast<std::size_t>(k) + 1;
      const double wk = win[static_cast<std::size_t>(k)];
      bx[static_cast<std::size_t>(k)] = wk * (x[i] - mx);
      bd[static_cast<std::size_t>(k)] = wk * (s.y[i] - s.y[i - 1] - md);
      bu[static_cast<std::size_t>(k)] = wk * (s.u[i] - mu);
    }
    fft.fwd(X, bx);
    fft.fwd(D, bd);
    if (closed) fft.fwd(U, bu);
    for (std::size_t b = 1; b < bins; ++b) {
      Sxx[b] += std::norm(X[b]);
      Sdd[b] += std::norm(D[b]);
      Sxd[b] += std::conj(X[b]) * D[b];
      Sxu[b] += closed ? std::conj(X[b]) * U[b] : cd(std::norm(X[b]), 0.0);
    }
    ++segments;
  }
  assert(segments > 0);
  FrequencyResponse f;
  f.sample_rate_hz = 1.0 / s.sample_time_s;
  f.method = closed ? "welch-indirect" : "welch-h1";
  f.source = s.source;
  const double peak = *std::max_element(Sxx.begin() + 1, Sxx.end());
  const double T = s.sample_time_s;
  for (std::size_t b = 1; b < bins; ++b) {
    if (!(Sxx[b] >= o.min_relative_input_power * peak) || std::abs(Sxu[b]) == 0.0) continue;
    const double w = 2.0 * std::numbers::pi * static_cast<double>(b) / (L * T);
    const cd diff = 1.0 - std::exp(cd(0.0, -w * T));
    f.w_rad_s.push_back(w);
    f.h.push_back(Sxd[b] / Sxu[b] / diff);
    const double g = Sdd[b] > 0.0 ? std::min(1.0, std::norm(Sxd[b]) / (Sxx[b] * Sdd[b])) : 0.0;
    f.coherence.push_back(g);
    const double gc = std::clamp(g, 1e-12, 1.0 - 1e-12);
    f.log_stddev.push_back(std::sqrt((1.0 - gc) / (2.0 * static_cast<double>(segments) * gc)));
  }
  if (f.w_rad_s.size() < 4) throw InputError(s.source, 0, "too little broadband excitation for a Welch estimate");
  return f;
}

}  // namespace loopsmith::ident
