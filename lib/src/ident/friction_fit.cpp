// fit-plant --friction: output error with the stick-slip element in the model
// (ident::fit_time_domain_friction, whose comment in ident/fit.hpp states the model).
//
// The model is a Wiener system: the plant moves the actuator, the element sits between the
// actuator and the joint the log reads, and nothing of the element goes back into the plant. So
// the actuator's path depends on the plant and the bias alone, the joint's on the path and
// (d, b) alone: the path is computed once for every (d, b) the search tries (the grid, the scan
// of b, the Jacobian's columns in d and b), and y0 enters as a constant (its columns are 1).
//
// Sampled, the model's output is smooth in the parameters plus a staircase: every parameter moves
// the events, and an event moving to another sample moves that sample's output by a whole jump
// ((r - 1) d at a breakaway). Worse, the dead travel b = (1 + r) d from a reversal to the
// breakaway moves only which sample a breakaway falls in (after one the joint sits at x -+ d
// whatever b is): in b the output is all staircase, flat between steps. Two models therefore:
// - smooth: each jump J blended linearly across the sample instant nearest to it, over a period
//   centred there: the output at that instant y_stuck + J (1/2 - tau), tau the event's time from
//   it in periods. The sampled output is y_stuck for tau > 0 and y_stuck + J for tau < 0: the
//   blend is continuous in every parameter and off by nothing on average over where events fall
//   (our derivation; tested on the rig's logs, tests/ident/friction_fit_test.cpp), so that
//   Levenberg-Marquardt finds the basin;
// - sampled: the rig's; slopes as secants over many steps of the staircase, and b by a scan.
#include <Eigen/Dense>
#include <algorithm>
#include <cassert>
#include <ceres/ceres.h>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>

#include "loopsmith/error.hpp"
#include "loopsmith/ident/fit.hpp"
#include "loopsmith/ident/frf.hpp"
#include "loopsmith/lti/discretize.hpp"
#include "loopsmith/lti/state_space.hpp"
#include "loopsmith/lti/zpk.hpp"
#include "loopsmith/model/nonlinearity.hpp"
#include "detail/parallel.hpp"
#include "ident/fit_support.hpp"
#include "ident/friction_detail.hpp"

namespace loopsmith::ident {

using model::PlantFit;
using model::Signals;
using namespace fit_support;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kS = kFrictionFitSubsteps;

// The actuator's path over one log: its value at each substep's start (and the last one's end),
// its slopes at each substep's two ends, per substep.
struct Path {
  std::vector<double> c, v0, v1;
};

// Where on the monotone piece [from, to] of the Hermite the path reaches `target` (it lies
// between the piece's ends): Newton inside the bracket, bisection where Newton leaves it.
double crossing(double from, double to, double target, double p0, double p1, double v0, double v1) {
  const auto f = [&](double th) { return model::hermite_at(th, p0, p1, v0, v1) - target; };
  double lo = from, hi = to, flo = f(lo);
  double th = 0.5 * (lo + hi);
  for (int it = 0; it < 60 && hi - lo > 1e-12; ++it) {
    const double v = f(th);
    if ((v < 0.0) == (flo < 0.0)) {
      lo = th;
      flo = v;
    } else {
      hi = th;
    }
    const double th2 = th * th;
    const double slope = (6 * th2 - 6 * th) * p0 + (3 * th2 - 4 * th + 1) * v0 + (-6 * th2 + 6 * th) * p1 + (3 * th2 - 2 * th) * v1;
    const double next = slope != 0.0 ? th - v / slope : lo - 1.0;
    if (std::abs(next - th) < 1e-13) return next > lo && next < hi ? next : th;
    th = next > lo && next < hi ? next : 0.5 * (lo + hi);
  }
  return th;
}

class FrictionOutputError final : public ceres::CostFunction {
 public:
  FrictionOutputError(const std::vector<const Signals*>& logs, const ModelStructure& m, double T)
      : logs_(logs), m_(m), T_(T), p_(parameter_count(m)), P_(p_ + 3 + static_cast<int>(logs.size())) {
    for (const Signals* l : logs) rows_ += static_cast<int>(l->y.size());
    set_num_residuals(rows_);
    mutable_parameter_block_sizes()->push_back(P_);
  }
  int parameters() const { return P_; }
  int rows() const { return rows_; }
  int lnd() const { return P_ - 2; }
  int lnb() const { return P_ - 1; }
  void set_width(double samples) { width_ = samples; }
  /// Columns the Jacobian leaves at 0 (parameters held by the solver).
  void hold(std::vector<int> held) { held_ = std::move(held); }

  bool Evaluate(double const* const* params, double* residuals, double** jacobians) const override {
    const double* q = params[0];
    const std::vector<Path>* base = path_at(q);
    if (!base) return false;
    double* J = jacobians ? jacobians[0] : nullptr;
    if (J) {
      const auto P = static_cast<std::size_t>(P_);
      std::fill(J, J + static_cast<std::size_t>(rows_) * P, 0.0);
      // y0 of log l: 1 on its rows.
      std::size_t row = 0;
      for (std::size_t l = 0; l < logs_.size(); ++l)
        for (std::size_t k = 0; k < logs_[l]->y.size(); ++k) J[row++ * P + static_cast<std::size_t>(p_ + 1) + l] = 1.0;
      if (width_ > 0.0) return analytic_jacobian(*base, q, residuals, J);  // the residuals on the same walk
    }
    if (!pass(*base, q, residuals)) return false;
    if (!J) return true;
    const auto P = static_cast<std::size_t>(P_);
    // The sampled model: central secants over many steps of the staircase (1e-3 of each plant
    // parameter, the bias against a floor of 1 count; ln d +- 0.01, ln b +- 0.05), the columns
    // shared among the cores: theta and the bias move the path, ln d and ln b only the element.
    std::vector<int> columns;
    for (int j = 0; j < P_; ++j)
      if ((j <= p_ || j >= lnd()) && std::find(held_.begin(), held_.end(), j) == held_.end()) columns.push_back(j);
    bool ok = true;
    std::mutex failed;
    analysis::detail::parallel_each(columns.size(), [&](std::size_t i) {
      const int j = columns[i];
      const double h = j == lnb() ? 0.05 : j == lnd() ? 0.01 : 1e-3 * std::max(std::abs(q[j]), j < p_ ? 1e-300 : 1.0);
      std::vector<double> qp(q, q + P_);
      std::vector<double> rp(static_cast<std::size_t>(rows_)), rm(rp.size());
      std::vector<Path> moved;
      const auto residuals_at = [&](double step, std::vector<double>& out) {
        qp[static_cast<std::size_t>(j)] = q[j] + step;
        if (j >= lnd()) return pass(*base, qp.data(), out.data());
        return path_of(qp.data(), moved) && pass(moved, qp.data(), out.data());
      };
      if (!residuals_at(h, rp) || !residuals_at(-h, rm)) {
        const std::lock_guard<std::mutex> lock(failed);
        ok = false;
        return;
      }
      const auto col = static_cast<std::size_t>(j);
      for (std::size_t k = 0; k < rp.size(); ++k) J[k * P + col] = (rp[k] - rm[k]) / (2.0 * h);
    });
    return ok;
  }

  /// Residuals y_m - y of every log at q (false where the model cannot be simulated).
  bool residuals(const double* q, double* r) const {
    const std::vector<Path>* base = path_at(q);
    return base && pass(*base, q, r);
  }
  /// The same on the path of the last call's plant and bias, for a new (d, b) and y0s: the grid's
  /// and the scan's (their plant held).
  bool residuals_on_last_path(const double* q, double* r) const { return pass(cache_, q, r); }

 private:
  // The base path, kept for the next call at the same plant and bias (Ceres evaluates a point's
  // cost, then its Jacobian).
  const std::vector<Path>* path_at(const double* q) const {
    if (cached_ && std::equal(q, q + p_ + 1, key_.begin())) return &cache_;
    cached_ = false;
    if (!path_of(q, cache_)) return nullptr;
    key_.assign(q, q + p_ + 1);
    cached_ = true;
    return &cache_;
  }

  bool path_of(const double* q, std::vector<Path>& out) const {
    std::vector<double> theta(q, q + p_);
    if (!usable(m_, theta) || !std::isfinite(q[p_]))
      return false;
    const lti::TransferFunction g = model_of(m_, theta);
    const auto sub = lti::zoh_state_space(g, T_ / kS);
    const auto ss = lti::realize(lti::zpk(g));  // the realization zoh_state_space integrates
    if (sub.Phi.rows() != ss.order() || !sub.Phi.allFinite() || !sub.Gamma.allFinite()) return false;
    out.resize(logs_.size());
    switch (ss.order()) {
      case 1: return path<1>(sub, ss, q[p_], out);
      case 2: return path<2>(sub, ss, q[p_], out);
      case 3: return path<3>(sub, ss, q[p_], out);
      case 4: return path<4>(sub, ss, q[p_], out);
      default: return path<Eigen::Dynamic>(sub, ss, q[p_], out);
    }
  }

  template <int N>
  bool path(const lti::DiscreteStateSpace& sub, const lti::StateSpaceModel& ss, double bias, std::vector<Path>& out) const {
    using Mat = Eigen::Matrix<double, N, N>;
    using Vec = Eigen::Matrix<double, N, 1>;
    using Row = Eigen::Matrix<double, 1, N>;
    const Mat Phi = sub.Phi;
    const Vec Gamma = sub.Gamma;
    const Row C = ss.C, CA = ss.C * ss.A;
    const double cb = ss.C.dot(ss.B), h = T_ / kS;
    Vec x(ss.order()), x1(ss.order());
    for (std::size_t l = 0; l < logs_.size(); ++l) {
      const Signals& s = *logs_[l];
      Path& p = out[l];
      const std::size_t n = s.u.size() * kS;
      p.c.resize(n + 1);
      p.v0.resize(n);
      p.v1.resize(n);
      x.setZero();
      std::size_t i = 0;
      p.c[0] = 0.0;
      for (const double u : s.u) {
        const double v = u + bias;
        for (int j = 0; j < kS; ++j, ++i) {
          p.v0[i] = h * (CA.dot(x) + cb * v);
          x1.noalias() = Phi * x;
          x1 += Gamma * v;
          x.swap(x1);
          p.c[i + 1] = C.dot(x);
          p.v1[i] = h * (CA.dot(x) + cb * v);
        }
      }
      if (!x.allFinite()) return false;
    }
    return true;
  }

  // The joint along the paths, element at rest and centred in its play at the start of each log.
  bool pass(const std::vector<Path>& paths, const double* q, double* r) const { return walk<false>(paths, nullptr, q, r, nullptr); }

  // The smooth model's Jacobian, by the chain rule along the walk: the path's sensitivities to the
  // plant and the bias (forward differences of whole paths, 1e-7 of each parameter; the path is
  // smooth in them), carried through the element (slipping, the joint moves with the path and
  // its sensitivities; stuck, it keeps those of where it stuck), and each breakaway's time moved
  // by the implicit function theorem on path(t) = y_stuck -+ r d.
  bool analytic_jacobian(const std::vector<Path>& base, const double* q, double* residuals, double* J) const {
    const int np = p_ + 1;
    std::vector<std::vector<Path>>& moved = moved_;  // kept between calls: megabytes a call otherwise
    moved.resize(static_cast<std::size_t>(np));
    std::vector<double> step(static_cast<std::size_t>(np));
    bool ok = true;
    std::mutex failed;
    analysis::detail::parallel_each(static_cast<std::size_t>(np), [&](std::size_t j) {
      std::vector<double> qp(q, q + P_);
      step[j] = 1e-7 * std::max(std::abs(q[j]), static_cast<int>(j) < p_ ? 1e-300 : 1.0);
      qp[j] += step[j];
      if (!path_of(qp.data(), moved[j])) {
        const std::lock_guard<std::mutex> lock(failed);
        ok = false;
      }
    });
    if (!ok) return false;
    std::vector<Path>& sens = sens_;  // [substep * np + j]
    sens.resize(logs_.size());
    for (std::size_t l = 0; l < logs_.size(); ++l) {
      const Path& b = base[l];
      Path& d = sens[l];
      d.c.resize(b.c.size() * static_cast<std::size_t>(np));
      d.v0.resize(b.v0.size() * static_cast<std::size_t>(np));
      d.v1.resize(b.v1.size() * static_cast<std::size_t>(np));
      for (std::size_t j = 0; j < static_cast<std::size_t>(np); ++j) {
        const Path& m = moved[j][l];
        for (std::size_t i = 0; i < b.c.size(); ++i) d.c[i * static_cast<std::size_t>(np) + j] = (m.c[i] - b.c[i]) / step[j];
        for (std::size_t i = 0; i < b.v0.size(); ++i) {
          d.v0[i * static_cast<std::size_t>(np) + j] = (m.v0[i] - b.v0[i]) / step[j];
          d.v1[i * static_cast<std::size_t>(np) + j] = (m.v1[i] - b.v1[i]) / step[j];
        }
      }
    }
    if (!walk<true>(base, &sens, q, residuals, J)) return false;
    for (const int h : held_)
      for (std::size_t k = 0; k < static_cast<std::size_t>(rows_); ++k) J[k * static_cast<std::size_t>(P_) + static_cast<std::size_t>(h)] = 0.0;
    return true;
  }

  // The walk itself; with Jac, the Jacobian rows of the plant, the bias, ln d and ln b into J
  // (the y0 columns are the caller's).
  template <bool Jac>
  bool walk(const std::vector<Path>& paths, const std::vector<Path>* sens, const double* q, double* r, double* J) const {
    const double d = std::exp(q[lnd()]), b = std::exp(q[lnb()]), ratio = b / d - 1.0;
    if (!(d > 0.0 && std::isfinite(d) && std::isfinite(ratio))) return false;
    const model::StickSlipLaw law{d, std::max(1.0, ratio)};
    const int np = p_ + 1, ng = np + 2;  // the gradient: plant and bias, then ln d, ln b
    const auto P = static_cast<std::size_t>(P_);
    // The joint's gradient, and the path's at a point of a substep.
    std::vector<double> gy(Jac ? static_cast<std::size_t>(ng) : 0), gx(gy.size()), ge(gy.size());
    const auto path_gradient = [&](const Path& sp, std::size_t i, double th, double* out) {
      const double th2 = th * th, th3 = th2 * th;
      const double h00 = 2 * th3 - 3 * th2 + 1, h10 = th3 - 2 * th2 + th, h01 = -2 * th3 + 3 * th2, h11 = th3 - th2;
      const double* c0 = &sp.c[i * static_cast<std::size_t>(np)];
      const double* c1 = c0 + np;
      const double* v0 = &sp.v0[i * static_cast<std::size_t>(np)];
      const double* v1 = &sp.v1[i * static_cast<std::size_t>(np)];
      for (int j = 0; j < np; ++j) out[j] = h00 * c0[j] + h10 * v0[j] + h01 * c1[j] + h11 * v1[j];
    };
    struct Event {
      double t, jump;
      std::size_t grad;  // offset of its gradients in event_grads: d t / d q, then d jump / d q
    };
    std::size_t row = 0;
    for (std::size_t l = 0; l < logs_.size(); ++l) {
      const Signals& s = *logs_[l];
      const Path& p = paths[l];
      const double y0 = q[p_ + 1 + static_cast<int>(l)];
      model::ElementState es{0.0, 0.0, 0};
      if constexpr (Jac) std::fill(gy.begin(), gy.end(), 0.0);
      const std::size_t first = row;
      std::size_t i = 0;
      std::vector<Event> events;
      std::vector<double> event_grads;
      const auto write_row = [&](std::size_t k) {
        double* Jr = J + k * P;
        for (int j = 0; j < np; ++j) Jr[j] = gy[static_cast<std::size_t>(j)];
        Jr[lnd()] = gy[static_cast<std::size_t>(np)];
        Jr[lnb()] = gy[static_cast<std::size_t>(np) + 1];
      };
      for (std::size_t k = 0; k < s.y.size(); ++k) {
        r[row] = y0 + es.y - s.y[k];
        if constexpr (Jac) write_row(row);
        ++row;
        for (int j = 0; j < kS; ++j, ++i) {
          const double c0 = p.c[i], c1 = p.c[i + 1], v0 = p.v0[i], v1 = p.v1[i];
          double ends[3];
          const int pieces = model::hermite_pieces(c0, c1, v0, v1, ends);
          double from = 0.0;
          for (int e = 0; e < pieces; ++e) {
            const double to = ends[e];
            const model::ElementState next = law.step(es, e + 1 == pieces ? c1 : model::hermite_at(to, c0, c1, v0, v1));
            const bool breakaway = next.mode != 0 && next.mode != es.mode;
            if (width_ > 0.0 && breakaway && law.r > 1.0) {
              // A breakaway on this piece, where the input reached the stuck joint -+ r d (a
              // slip reversed at the piece's start sticks there first); the output jumps by
              // J = -+ (r - 1) d = -+ (b - 2 d).
              const double th = crossing(from, to, es.y + next.mode * law.r * d, c0, c1, v0, v1);
              events.push_back({static_cast<double>(k) + (j + th) / kS, next.mode * (law.r - 1.0) * d, event_grads.size()});
              if constexpr (Jac) {
                // g(t, q) = path(t) - y_stuck - mode (b - d) = 0: dt/dq = -(dg/dq) / path'(t).
                const double th2 = th * th;
                const double slope = (6 * th2 - 6 * th) * c0 + (3 * th2 - 4 * th + 1) * v0 + (-6 * th2 + 6 * th) * c1 +
                                     (3 * th2 - 2 * th) * v1;  // per substep
                path_gradient((*sens)[l], i, th, gx.data());
                for (int g = 0; g < np; ++g) ge[static_cast<std::size_t>(g)] = gx[static_cast<std::size_t>(g)] - gy[static_cast<std::size_t>(g)];
                ge[static_cast<std::size_t>(np)] = -gy[static_cast<std::size_t>(np)] + next.mode * d;
                ge[static_cast<std::size_t>(np) + 1] = -gy[static_cast<std::size_t>(np) + 1] - next.mode * b;
                for (int g = 0; g < ng; ++g) event_grads.push_back(-ge[static_cast<std::size_t>(g)] / (slope * kS));  // in samples
                for (int g = 0; g < np; ++g) event_grads.push_back(0.0);
                event_grads.push_back(-2.0 * next.mode * d);
                event_grads.push_back(next.mode * b);
              }
            }
            if constexpr (Jac) {
              if (next.mode != 0) {
                // Slipping at the piece's end: the joint is the path -+ d there.
                path_gradient((*sens)[l], i, to, gy.data());
                gy[static_cast<std::size_t>(np)] = -next.mode * d;
                gy[static_cast<std::size_t>(np) + 1] = 0.0;
              }
            }
            es = next;
            from = to;
          }
        }
      }
      // Each jump J at time t_e (in samples) spread into a ramp over width_ samples centred there:
      // the output at sample t gains J (ramp(t) - step(t)), ramp = clamp((t - t_e) / width_ + 1/2,
      // 0, 1). At width 1 each event moves only the sample instant nearest to it, by J (1/2 - tau),
      // tau the event's time from it: 0 on average over where events fall.
      const auto n = static_cast<double>(s.y.size());
      for (const Event& ev : events) {
        const double lo = std::max(0.0, std::ceil(ev.t - 0.5 * width_)), hi = std::min(n - 1.0, std::floor(ev.t + 0.5 * width_));
        for (double t = lo; t <= hi; t += 1.0) {
          const double u = (t - ev.t) / width_ + 0.5;
          const double ramp = std::clamp(u, 0.0, 1.0), stepped = t >= ev.t ? 1.0 : 0.0;
          const std::size_t at = first + static_cast<std::size_t>(t);
          r[at] += ev.jump * (ramp - stepped);
          if constexpr (Jac) {
            const double* dt = &event_grads[ev.grad];
            const double* dj = dt + ng;
            const double slide = u > 0.0 && u < 1.0 ? -ev.jump / width_ : 0.0;  // d(J ramp)/d t_e
            double* Jr = J + at * P;
            for (int g = 0; g < ng; ++g) {
              const int col = g < np ? g : g == np ? lnd() : lnb();
              Jr[col] += dj[g] * (ramp - stepped) + slide * dt[g];
            }
          }
        }
      }
    }
    return std::all_of(r, r + rows_, [](double v) { return std::isfinite(v); });
  }

  std::vector<const Signals*> logs_;
  ModelStructure m_;
  double T_;
  int p_, P_;
  int rows_ = 0;
  double width_ = 0.0;  // the jumps spread over this many samples; 0: the rig's sampled output
  std::vector<int> held_;
  mutable std::vector<Path> cache_;
  mutable std::vector<std::vector<Path>> moved_;
  mutable std::vector<Path> sens_;
  mutable std::vector<double> key_;
  mutable bool cached_ = false;
};

// The describing-function start. Open loop, the actuator of a linear plant driven by a sine
// moves as a sine, and the element's output's first harmonic is N(A) times the actuator's, A the
// actuator's amplitude: so at each step of a stepped sine H = P N(A) with A = |P| U, U the
// command's amplitude, exactly in the periodic state (closed loop, approximately: the command
// carries the friction's harmonics). For a friction (d, r): A from |H| U = |N(A)| A (the
// joint's amplitude, increasing in A past the breakaway), then P = H / N(A), and the plant
// fitted to those points. Points where N < 0.3 (the joint mostly stuck: P = H / N magnifies
// their noise) are left out; none is left: no plant.
std::optional<std::vector<double>> describing_function_plant(const model::FrequencyResponse& f, double d, double r,
                                                             const FitOptions& o) {
  const auto element = model::make_stick_slip(d, r);
  const auto amplitude = [&](double A) { return std::abs(model::describing_function(*element, A)) * A; };
  model::FrequencyResponse c;
  for (std::size_t i = 0; i < f.w_rad_s.size(); ++i) {
    const double joint = std::abs(f.h[i]) * f.command_amplitude[i];
    if (!(joint > 0.0) || !std::isfinite(f.log_stddev[i])) continue;
    double lo = element->threshold(), hi = joint + (1.0 + r) * d;  // |N(A)| A <= A - d < hi
    for (int it = 0; it < 60; ++it) (amplitude(0.5 * (lo + hi)) < joint ? lo : hi) = 0.5 * (lo + hi);
    const std::complex<double> N = model::describing_function(*element, hi);
    if (std::abs(N) < 0.3) continue;
    c.w_rad_s.push_back(f.w_rad_s[i]);
    c.h.push_back(f.h[i] / N);
    c.coherence.push_back(f.coherence[i]);
    c.log_stddev.push_back(f.log_stddev[i]);
  }
  if (static_cast<int>(c.w_rad_s.size()) * 2 < parameter_count(o.structure) + 4) return std::nullopt;
  FitOptions fo = o;
  fo.friction = false;
  fo.max_iterations = 30;
  const PlantFit fit = fit_frequency_response(c, fo);
  if (!fit.converged) return std::nullopt;
  return fit.theta;
}

// The stepped sines' responses as the friction model gives them, H_i = P(w_i) N(|P(w_i)| U_i)
// (P the sampled plant, N the element's describing function), against the measured H_i: the
// log-complex error of fit_frequency_response. Parameters theta, ln d, ln(r - 1).
struct DescribingFunctionError {
  const model::FrequencyResponse* f;
  ModelStructure m;
  double fs;
  std::vector<double> weight;
  bool operator()(double const* const* params, double* residuals) const {
    const int p = parameter_count(m);
    const std::vector<double> theta(params[0], params[0] + p);
    const double d = std::exp(params[0][p]), ratio = 1.0 + std::exp(params[0][p + 1]);
    if (!usable(m, theta) || !(d > 0.0) || !std::isfinite(ratio)) return false;
    const auto element = model::make_stick_slip(d, ratio);
    auto resp = model_response(model_of(m, theta), f->w_rad_s, fs);
    for (std::size_t i = 0; i < resp.size(); ++i) {
      const std::complex<double> N = model::describing_function(*element, std::abs(resp[i]) * f->command_amplitude[i]);
      // Below the breakaway the model's joint does not move (N = 0): a floor of 1e-6 on its
      // response keeps the error finite and large.
      resp[i] *= std::abs(N) > 1e-6 ? N : 1e-6;
    }
    return log_complex_residuals(*f, resp, weight, residuals);
  }
};

struct DescribingFunctionFit {
  std::vector<double> theta;
  double d = 0.0, r = 1.0;
};

// The describing-function fit of the logs' stepped sines (their informative points in one
// response, every level): from the plants a (d, r) grid implies (describing_function_plant), the
// two best cells refined by Levenberg-Marquardt on DescribingFunctionError. Nothing without
// stepped sines, or where no cell gives a plant.
std::optional<DescribingFunctionFit> describing_function_fit(const std::vector<const Signals*>& logs, const FitOptions& o) {
  const ModelStructure& m = o.structure;
  const int p = parameter_count(m);
  model::FrequencyResponse all;
  for (const Signals* l : logs) {
    if (!looks_stepped(*l)) continue;
    const model::FrequencyResponse f = informative(analyze_stepped_sine(*l));
    all.w_rad_s.insert(all.w_rad_s.end(), f.w_rad_s.begin(), f.w_rad_s.end());
    all.h.insert(all.h.end(), f.h.begin(), f.h.end());
    all.coherence.insert(all.coherence.end(), f.coherence.begin(), f.coherence.end());
    all.log_stddev.insert(all.log_stddev.end(), f.log_stddev.begin(), f.log_stddev.end());
    all.command_amplitude.insert(all.command_amplitude.end(), f.command_amplitude.begin(), f.command_amplitude.end());
  }
  if (static_cast<int>(all.w_rad_s.size()) < p + 2) return std::nullopt;
  auto* functor = new DescribingFunctionError{&all, m, 1.0 / logs[0]->sample_time_s, {}};
  for (std::size_t i = 0; i < all.w_rad_s.size(); ++i) functor->weight.push_back(point_weight(all, i));
  ceres::DynamicNumericDiffCostFunction<DescribingFunctionError, ceres::CENTRAL> cost(functor);
  cost.AddParameterBlock(p + 2);
  cost.SetNumResiduals(static_cast<int>(2 * all.w_rad_s.size()));
  std::vector<double> residuals(static_cast<std::size_t>(2 * all.w_rad_s.size()));
  std::vector<std::pair<double, std::vector<double>>> cells;
  for (const double d : {0.1e-3, 0.2e-3, 0.3e-3, 0.45e-3, 0.7e-3, 1e-3, 1.5e-3, 2.2e-3, 3.3e-3, 5e-3, 7.5e-3, 11e-3, 16e-3, 24e-3,
                         36e-3, 54e-3})
    for (const double ratio : {1.2, 1.6, 2.2, 3.0, 4.0, 5.5, 8.0}) {
      const auto theta = describing_function_plant(all, d, ratio, o);
      if (!theta) continue;
      std::vector<double> x = *theta;
      x.push_back(std::log(d));
      x.push_back(std::log(ratio - 1.0));
      const double* xp[1] = {x.data()};
      if (!(*functor)(xp, residuals.data())) continue;
      double v = 0.0;
      for (const double e : residuals) v += e * e;
      cells.emplace_back(v, x);
    }
  std::sort(cells.begin(), cells.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::optional<DescribingFunctionFit> best;
  double low = std::numeric_limits<double>::infinity();
  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  for (std::size_t c = 0; c < std::min<std::size_t>(2, cells.size()); ++c) {
    std::vector<double> x = cells[c].second;
    ceres::Problem problem(po);
    problem.AddResidualBlock(&cost, nullptr, x.data());
    problem.SetParameterLowerBound(x.data(), p + 1, std::log(1e-3));
    ceres::Solver::Summary summary;
    ceres::Solve(solver_options(50), &problem, &summary);
    if (summary.final_cost < low && finite_all(x)) {
      low = summary.final_cost;
      best = DescribingFunctionFit{{x.begin(), x.begin() + p}, std::exp(x[static_cast<std::size_t>(p)]),
                                   1.0 + std::exp(x[static_cast<std::size_t>(p) + 1])};
    }
  }
  return best;
}

}  // namespace

namespace friction_detail {

bool smooth_model(const std::vector<const Signals*>& logs, const ModelStructure& m, const std::vector<double>& q,
                  std::vector<double>& residuals, std::vector<double>* jacobian) {
  FrictionOutputError cost(logs, m, logs[0]->sample_time_s);
  cost.set_width(1.0);
  assert(static_cast<int>(q.size()) == cost.parameters());
  residuals.resize(static_cast<std::size_t>(cost.rows()));
  if (jacobian) jacobian->resize(residuals.size() * q.size());
  const double* params[1] = {q.data()};
  double* jacobians[1] = {jacobian ? jacobian->data() : nullptr};
  return cost.Evaluate(params, residuals.data(), jacobian ? jacobians : nullptr);
}

}  // namespace friction_detail

PlantFit fit_time_domain_friction(const std::vector<const Signals*>& logs, const PlantFit& start, const FitOptions& o) {
  check_structure(o.structure);
  if (logs.empty()) throw UsageError("fit_time_domain_friction: no log");
  for (const Signals* l : logs)
    if (l->sample_time_s != logs[0]->sample_time_s)
      throw UsageError(fmt::format("{}: logs fitted together must share one sample rate ({:g} Hz, not {:g} Hz)", l->source,
                                   1.0 / logs[0]->sample_time_s, 1.0 / l->sample_time_s));
  if (o.deadzone) throw UsageError("`FitOptions::friction` with `FitOptions::deadzone`: fit one nonlinearity at a time");
  const ModelStructure& m = o.structure;
  const int p = parameter_count(m);
  assert(static_cast<int>(start.theta.size()) == p);
  const auto owned = std::make_unique<FrictionOutputError>(logs, m, logs[0]->sample_time_s);
  FrictionOutputError* cost = owned.get();
  const int P = cost->parameters();
  const auto lnd = static_cast<std::size_t>(cost->lnd()), lnb = static_cast<std::size_t>(cost->lnb());
  std::vector<double> q(start.theta);
  q.push_back(start.bias_counts);
  for (std::size_t l = 0; l < logs.size(); ++l) q.push_back(l == 0 ? start.y0_rad : logs[l]->y.front());
  q.push_back(std::log(1e-3));
  q.push_back(std::log(3e-3));
  std::vector<double> r(static_cast<std::size_t>(cost->rows()));
  const auto sse = [&](bool ok) {
    if (!ok) return std::numeric_limits<double>::infinity();
    double v = 0.0;
    for (const double x : r) v += x * x;
    return v;
  };
  const auto sse_of = [&](const std::vector<double>& at) { return sse(cost->residuals(at.data(), r.data())); };
  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Solver::Options so = solver_options(o.max_iterations);
  so.function_tolerance = 1e-7;  // the smooth model: a basin, not its last digit (the sampled model refines)
  so.max_num_iterations = std::min(o.max_iterations, 40);
  ceres::Solver::Summary summary;
  const auto solve = [&](std::vector<double>& x, const std::vector<int>& held) {
    cost->hold(held);
    ceres::Problem problem(po);
    problem.AddResidualBlock(cost, nullptr, x.data());
    if (!held.empty()) problem.SetManifold(x.data(), new ceres::SubsetManifold(P, held));
    ceres::Solve(so, &problem, &summary);
    cost->hold({});
  };
  const auto set_friction = [&](std::vector<double>& x, double d, double ratio) {
    x[lnd] = std::log(d);
    x[lnb] = std::log((1.0 + ratio) * d);
  };
  // The residuals' sum of squares with each log's y0 moved to their mean there, x's y0s moved
  // with them.
  const auto centred = [&](std::vector<double>& x, const std::vector<double>& e, double v) {
    return std::isfinite(v) ? centre_logs(logs, e, x.data() + p + 1, -1.0) : v;
  };
  // The best of frictions (d, r) on the plant of x, the element alone on its path (computed
  // once), the cores sharing the candidates; x takes it, its y0s centred.
  const auto best_friction = [&](std::vector<double>& x, const std::vector<std::pair<double, double>>& candidates) {
    sse_of(x);  // the path
    std::vector<double> values(candidates.size(), std::numeric_limits<double>::infinity());
    std::vector<std::vector<double>> points(candidates.size());
    analysis::detail::parallel_for(candidates.size(), [&](std::size_t begin, std::size_t end) {
      std::vector<double> e(r.size());
      for (std::size_t i = begin; i < end; ++i) {
        std::vector<double> t = x;
        set_friction(t, candidates[i].first, candidates[i].second);
        if (!cost->residuals_on_last_path(t.data(), e.data())) continue;
        double v = 0.0;
        for (const double y : e) v += y * y;
        values[i] = centred(t, e, v);
        points[i] = std::move(t);
      }
    }, 16);
    const auto best = static_cast<std::size_t>(std::min_element(values.begin(), values.end()) - values.begin());
    if (std::isfinite(values[best])) x = points[best];
    return values[best];
  };

  // 1. The plant and d from the stepped sines' responses (the describing-function fit), which
  // the time-domain model's cost, rough in the friction, cannot find from the linear fit: under
  // heavy friction that plant is 17 % off on wn, and Levenberg-Marquardt from it lands in another
  // basin (while with the friction held at the truth the plant converges in a few iterations).
  const auto df = describing_function_fit(logs, o);
  cost->set_width(1.0);
  if (df) {
    // The plant's bias and y0 in the time domain, the friction held at the describing
    // function's (the scan below moves the element alone on this path).
    std::copy(df->theta.begin(), df->theta.end(), q.begin());
    set_friction(q, df->d, std::clamp(df->r, 1.05, 10.0));
    centred(q, r, sse_of(q));
    solve(q, {static_cast<int>(lnd), static_cast<int>(lnb)});
  }
  // 2. The friction on that plant, the element alone on its path: d near the describing
  // function's (which the joint's amplitude sets) and r from 1.02 to 10 (which it barely sets:
  // the breakaway's timing does), or without stepped sines the whole range of both.
  {
    std::vector<std::pair<double, double>> coarse;
    std::vector<double> ds;
    if (df)
      for (const double f : {0.85, 0.9, 0.95, 1.0, 1.05, 1.1, 1.15}) ds.push_back(f * df->d);
    else
      for (double d = 0.1e-3; d < 60e-3; d *= 1.25) ds.push_back(d);
    for (const double d : ds)
      for (double x = 1.02; x < 10.0; x *= 1.12) coarse.emplace_back(d, x);
    best_friction(q, coarse);
    // ... then finer about the best: d by 1 %, r by 1.5 %.
    const double d0 = std::exp(q[lnd]), r0 = std::exp(q[lnb]) / d0 - 1.0;
    std::vector<std::pair<double, double>> fine;
    for (int i = -3; i <= 3; ++i)
      for (int j = -6; j <= 6; ++j) fine.emplace_back(d0 * (1.0 + 0.01 * i), std::max(1.0, r0 * (1.0 + 0.015 * j)));
    best_friction(q, fine);
  }
  solve(q, {static_cast<int>(lnd), static_cast<int>(lnb)});
  solve(q, {});
  // 5. The rig's sampled model from there: Levenberg-Marquardt with ln b held, a scan of ln b
  // with the rest held, Levenberg-Marquardt again (what the blend leaves of r: 2.27 against 2.5
  // on a Table 1 log, 2.51 after).
  cost->set_width(0.0);
  // A step that takes less than one residual variance off the squared error is no progress (no
  // log can tell the two points apart), however long the staircase goes on offering such steps:
  // relative to the squared error, 1 / (rows - parameters). (With 1e-9, 1 of 8 logs simulated
  // from the bundled two-level log's fit ran out of its 200 iterations taking a twentieth of
  // one residual variance a step.)
  so.function_tolerance = 1.0 / std::max(1, cost->rows() - P);
  so.max_num_iterations = o.max_iterations;
  const auto held_solve = [&](std::vector<double>& x) {
    cost->hold({static_cast<int>(lnb)});
    ceres::Problem held(po);
    held.AddResidualBlock(cost, nullptr, x.data());
    held.SetManifold(x.data(), new ceres::SubsetManifold(P, {static_cast<int>(lnb)}));
    ceres::Solve(so, &held, &summary);
    cost->hold({});
  };
  const auto refine = [&](std::vector<double>& x) {
    held_solve(x);
    // The sampled cost is rough in b, its wells about a sample's travel wide (every breakaway
    // moves by a sample when b moves by the actuator's travel in one): a scan, not a bracket,
    // over +-40 % by 1 %, then +-1 % by 0.05 %.
    const double d = std::exp(x[lnd]);
    for (const auto& [span, step] : {std::pair{0.4, 0.01}, std::pair{0.01, 0.0005}}) {
      const double centre = x[lnb];
      std::vector<std::pair<double, double>> candidates;
      for (double t = -span; t <= span + 1e-12; t += step) candidates.emplace_back(d, std::exp(centre + t) / d - 1.0);
      best_friction(x, candidates);
    }
    held_solve(x);
  };
  refine(q);
  // 6. The sampled cost's wells in d lie about a percent apart (a breakaway moving by a sample),
  // and Levenberg-Marquardt keeps the one it is in: of 16 logs of one joint (tests/ident), 4
  // ended in a well 1.3 % above the others, its squared error some 2000 residual variances above
  // a neighbour's, and most of the rest had a better neighbour too. So the wells about it: d by
  // -+0.7 and 1.3 % with b held (where d moves, b's breakaways stay), each refined, the best
  // kept; once more about that. Measured on those 16 logs: d's scatter 1.9e-5 -> 7.7e-6 rad, r's
  // 0.023 -> 0.011, zeta's 1e-3 -> 9e-4 (six neighbours and three rounds: 8.4e-6, at twice the
  // time); the two-minute bundled log's fit 0.86 -> 1.6 s.
  for (int round = 0; round < 2; ++round) {
    const double base = sse_of(q);
    const double d0 = std::exp(q[lnd]), b0 = std::exp(q[lnb]);
    std::vector<double> best = q;
    double best_sse = base;
    ceres::Solver::Summary best_summary = summary;
    for (const double f : {0.987, 0.993, 1.007, 1.013}) {
      std::vector<double> x = q;
      set_friction(x, f * d0, std::max(1.0, b0 / (f * d0) - 1.0));
      centred(x, r, sse_of(x));
      refine(x);
      if (const double v = sse_of(x); v < best_sse) {
        best_sse = v;
        best = x;
        best_summary = summary;
      }
    }
    summary = best_summary;
    if (!(best_sse < base)) break;
    q = best;
  }
  sse_of(q);
  ceres::Problem problem(po);  // every parameter: the covariance
  problem.AddResidualBlock(cost, nullptr, q.data());
  PlantFit fit = start;
  fit.domain = "time";
  fit.points = cost->rows();
  fit.theta.assign(q.begin(), q.begin() + p);
  judge(fit, m, summary);
  double sigma2 = 0.0;
  // The residuals are not white: a stuck joint reads the same resolver count for many samples,
  // its quantization error held. s^2 (J^T J)^-1 assumes independent samples and would claim d to
  // 0.01 % where it is known to 1 %; it is scaled by the residuals' integrated autocorrelation
  // tau = 1 + 2 sum rho_k (each log's, the sum cut where rho first turns negative; the largest
  // over the logs): the samples per independent one.
  sse_of(q);
  const double tau = correlation_time(logs, r);
  const Eigen::MatrixXd cov = tau * covariance(problem, P, cost->rows(), &sigma2);
  {
    // Friction the log does not show is not written: the best fit with almost none (d 1 nrad,
    // r 1: a play no resolver sees) must leave more than chance would, 13.8 residual variances
    // (the 99.9 % point of chi-squared with the friction's 2 degrees of freedom) scaled by tau.
    const double with = sse_of(q);
    std::vector<double> none = q;
    set_friction(none, 1e-9, 1.0);
    centred(none, r, sse_of(none));
    cost->hold({static_cast<int>(lnd), static_cast<int>(lnb)});
    ceres::Problem free_problem(po);
    free_problem.AddResidualBlock(cost, nullptr, none.data());
    free_problem.SetManifold(none.data(), new ceres::SubsetManifold(P, {static_cast<int>(lnd), static_cast<int>(lnb)}));
    ceres::Solver::Summary free_summary;
    ceres::Solve(so, &free_problem, &free_summary);
    cost->hold({});
    const double without = sse_of(none), chance = 13.8 * tau * sigma2;
    if (!(without - with > chance)) {
      PlantFit linear = start;
      linear.friction_note = fmt::format(
          "the log shows no friction: stick-slip (d = {:.3g} mrad, r = {:.3g}) leaves {:.3g} rad^2 of squared error against "
          "{:.3g} without, under what chance gives ({:.3g}); the linear fit stands",
          1e3 * std::exp(q[lnd]), std::max(1.0, std::exp(q[lnb] - q[lnd]) - 1.0), with, without, chance);
      return linear;
    }
  }
  take_time_domain_parameters(fit, m, q, cov);
  fit.deadzone_counts = kNaN;
  model::PlantFriction f;
  f.coulomb_deflection_rad = std::exp(q[lnd]);
  f.stiction_ratio = std::max(1.0, std::exp(q[lnb]) / f.coulomb_deflection_rad - 1.0);
  const int a = static_cast<int>(lnd), b = static_cast<int>(lnb);
  f.coulomb_deflection_stddev = f.coulomb_deflection_rad * std::sqrt(std::max(cov(a, a), 0.0));
  // r + 1 = e^(ln b - ln d).
  f.stiction_ratio_stddev = (f.stiction_ratio + 1.0) * std::sqrt(std::max(cov(b, b) + cov(a, a) - 2.0 * cov(a, b), 0.0));
  fit.friction = f;
  fit.nrmse_fit_percent = nrmse_fit_percent(logs, sigma2 * std::max<double>(1.0, static_cast<double>(cost->rows()) - P));
  return fit;
}

}  // namespace loopsmith::ident
