#include "loopsmith/design/basesensor_tuning.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <numeric>
#include <thread>
#include <type_traits>

#include <fmt/format.h>
#include <nlopt.hpp>

namespace loopsmith::design {

namespace {

// Runs every task with gains g, the longest first, on the machine's cores.
template <class Gains>
std::vector<sim::TaskRun> run_all(const sim::FineMotionSetup& s, const std::vector<sim::FineMotionTask>& tasks,
                                  const Gains& g) {
  std::vector<sim::TaskRun> out(tasks.size());
  std::vector<std::size_t> order(tasks.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return tasks[a].duration_s > tasks[b].duration_s; });
  std::atomic<std::size_t> next{0};
  const auto work = [&] {
    for (std::size_t k; (k = next.fetch_add(1)) < order.size();) out[order[k]] = sim::run_task(s, tasks[order[k]], g);
  };
  const unsigned n = std::min<unsigned>(std::max(1u, std::thread::hardware_concurrency()),
                                        static_cast<unsigned>(tasks.size()));
  std::vector<std::thread> pool;
  for (unsigned i = 1; i < n; ++i) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  return out;
}

sim::PiGains decode_pi(const double* x) { return {std::pow(10.0, x[0]), std::pow(10.0, x[1])}; }

// The payloads the rest test is run with: none and each task's.
std::vector<double> rest_payloads(const BaseSensorTuningOptions& o) {
  std::vector<double> p{0.0};
  for (const auto& t : o.tasks)
    if (std::find(p.begin(), p.end(), t.payload_n) == p.end()) p.push_back(t.payload_n);
  return p;
}

// The rest test's worst over the payload variants and `rest_seeds` realizations of the base
// sensor's noise (the constraint must not hold by the luck of one).
template <class Gains>
double worst_rest(const sim::FineMotionSetup& s, const Gains& g, const BaseSensorTuningOptions& o) {
  double worst = 0.0;
  sim::FineMotionSetup sk = s;
  for (int k = 0; k < std::max(1, o.rest_seeds); ++k) {
    sk.arm.seed = s.arm.seed + static_cast<std::uint64_t>(k);
    for (double payload : rest_payloads(o)) {
      sim::RestTest r = o.rest;
      r.payload_n = payload;
      worst = std::max(worst, sim::rest_motion(sk, g, r).moving_fraction);
      if (worst > o.oscillation_moving_fraction) return worst;
    }
    if constexpr (std::is_same_v<Gains, sim::PiGains>) break;  // PI does not read the base sensor
  }
  return worst;
}

// Raises gain(level) from `from` by factors of 1.25 until the joint oscillates at rest, then
// bisects (log scale) the bracket to 1 %. Returns the level found, 0 when none up to `to`.
template <class Make>
double onset(const sim::FineMotionSetup& s, const BaseSensorTuningOptions& o, double from, double to, Make make,
             int& tests) {
  const auto osc = [&](double level) {
    ++tests;
    return sim::rest_motion(s, make(level), o.rest).moving_fraction > o.oscillation_moving_fraction;
  };
  double lo = from, hi = 0.0;
  if (osc(lo)) return lo;
  for (double x = from * 1.25; x <= to; x *= 1.25) {
    if (osc(x)) {
      hi = x;
      break;
    }
    lo = x;
  }
  if (hi == 0.0) return 0.0;
  while (hi / lo > 1.01) {
    const double mid = std::sqrt(lo * hi);
    (osc(mid) ? hi : lo) = mid;
  }
  return hi;
}

struct Problem {
  const sim::FineMotionSetup* s;
  const BaseSensorTuningOptions* o;
  std::vector<double> ref_rms;  // the rule PI's, per task
  bool pi = false;              // tuning the searched PI (2 gains) or the base sensor (3)
  int evaluations = 0;
  double best_f = 1e300;
  std::vector<double> best_x;

  double score(const std::vector<sim::TaskRun>& runs) const {
    double f = 0.0;
    for (std::size_t i = 0; i < runs.size(); ++i) f += runs[i].rms / ref_rms[i];
    return f / static_cast<double>(runs.size());
  }
  double eval(const double* x) {
    ++evaluations;
    double f = 0.0;
    if (pi) {
      const sim::PiGains g = decode_pi(x);
      const double rest = worst_rest(*s, g, *o);
      f = rest > o->oscillation_moving_fraction ? 10.0 + rest : score(run_all(*s, o->tasks, g));
    } else {
      const sim::BaseSensorTuning g =
          sim::from_loop(*s, {std::pow(10.0, x[0]), std::pow(10.0, x[1]), std::pow(10.0, x[2])});
      const double rest = worst_rest(*s, g, *o);
      f = rest > o->oscillation_moving_fraction ? 10.0 + rest : score(run_all(*s, o->tasks, g));
    }
    if (f < best_f) {
      best_f = f;
      best_x.assign(x, x + (pi ? 2 : 3));
    }
    return f;
  }
};

double objective_cb(unsigned, const double* x, double*, void* data) { return static_cast<Problem*>(data)->eval(x); }

void subplex(Problem& pb, std::vector<double> x, const std::vector<double>& lo, const std::vector<double>& hi,
             int evaluations) {
  nlopt::opt l(nlopt::LN_SBPLX, static_cast<unsigned>(x.size()));
  l.set_lower_bounds(lo);
  l.set_upper_bounds(hi);
  l.set_min_objective(objective_cb, &pb);
  l.set_maxeval(evaluations);
  l.set_xtol_abs(1e-3);  // 0.2 % in a gain
  l.set_initial_step(std::vector<double>(x.size(), 0.3));
  double f = 0.0;
  try {
    l.optimize(x, f);
  } catch (const std::exception&) {
    // a roundoff-limited or max-eval stop is an outcome; the best point is kept
  }
}

// The points of a log grid, cell centres of the box [lo, hi], n a side.
std::vector<std::vector<double>> grid(const std::vector<double>& lo, const std::vector<double>& hi, int n) {
  std::vector<std::vector<double>> pts{{}};
  for (std::size_t d = 0; d < lo.size(); ++d) {
    std::vector<std::vector<double>> next;
    for (const auto& p : pts)
      for (int k = 0; k < n; ++k) {
        auto q = p;
        q.push_back(lo[d] + (k + 0.5) / n * (hi[d] - lo[d]));
        next.push_back(std::move(q));
      }
    pts = std::move(next);
  }
  return pts;
}

// Screening for the global stage: each point held to the rest constraint and scored on the
// short tasks (a minute or less; all when none is), the points shared among the cores. Returns
// the `keep` best that keep the joint at rest, best first.
template <class Decode>
std::vector<std::vector<double>> screen(const sim::FineMotionSetup& s, const BaseSensorTuningOptions& o,
                                        const std::vector<double>& ref, const std::vector<std::vector<double>>& pts,
                                        Decode decode, std::size_t keep) {
  std::vector<std::size_t> short_tasks;
  for (std::size_t i = 0; i < o.tasks.size(); ++i)
    if (o.tasks[i].duration_s <= 60.0) short_tasks.push_back(i);
  if (short_tasks.empty())
    for (std::size_t i = 0; i < o.tasks.size(); ++i) short_tasks.push_back(i);
  std::vector<double> score(pts.size(), 1e300);
  std::atomic<std::size_t> next{0};
  const auto work = [&] {
    for (std::size_t k; (k = next.fetch_add(1)) < pts.size();) {
      const auto g = decode(pts[k].data());
      if (worst_rest(s, g, o) > o.oscillation_moving_fraction) continue;
      double f = 0.0;
      for (std::size_t i : short_tasks) f += sim::run_task(s, o.tasks[i], g).rms / ref[i];
      score[k] = f / static_cast<double>(short_tasks.size());
    }
  };
  std::vector<std::thread> pool;
  for (unsigned i = 1; i < std::max(1u, std::thread::hardware_concurrency()); ++i) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  std::vector<std::size_t> order(pts.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return score[a] < score[b]; });
  std::vector<std::vector<double>> best;
  for (std::size_t k = 0; k < order.size() && best.size() < keep && score[order[k]] < 1e300; ++k)
    best.push_back(pts[order[k]]);
  return best;
}

void say(const BaseSensorTuningOptions& o, const std::string& line) {
  if (o.progress) o.progress(line);
}

std::vector<double> rule_rms(const sim::FineMotionSetup& s, const BaseSensorTuningOptions& o, const PiRule& rule,
                             std::vector<sim::TaskRun>& runs) {
  runs = run_all(s, o.tasks, rule.gains);
  std::vector<double> r;
  for (const auto& t : runs) r.push_back(std::max(t.rms, 1e-12));
  return r;
}

sim::PiGains search_pi(const sim::FineMotionSetup& s, const BaseSensorTuningOptions& o, const PiRule& rule,
                       const std::vector<double>& ref, int& evaluations) {
  Problem pb{&s, &o, ref, true, 0, 1e300, {}};
  const std::vector<double> x0{std::log10(std::max(rule.gains.k_p, 1.0)), std::log10(std::max(rule.gains.k_i, 1.0))};
  const std::vector<double> lo{2.0, 0.0}, hi{7.0, 8.0};
  std::vector<double> x = x0;
  for (std::size_t i = 0; i < 2; ++i) x[i] = std::clamp(x[i], lo[i], hi[i]);
  pb.eval(x.data());
  // And the best of a log grid over the box, screened (the rule's point need not be near the
  // best PI's).
  for (const auto& x : screen(s, o, ref, grid(lo, hi, o.pi_grid_points), decode_pi, 3)) pb.eval(x.data());
  subplex(pb, pb.best_x, lo, hi, o.pi_search_evaluations);
  evaluations += pb.evaluations;
  return {std::pow(10.0, pb.best_x[0]), std::pow(10.0, pb.best_x[1])};
}

BaseSensorTuningResult report(const sim::FineMotionSetup& s, const BaseSensorTuningOptions& o, PiRule rule,
                              const std::vector<sim::TaskRun>& pi_runs, const sim::PiGains& searched,
                              const sim::BaseSensorTuning& g, int evaluations) {
  BaseSensorTuningResult r;
  r.pi_rule = rule;
  r.pi_searched = searched;
  r.gains = g;
  r.evaluations = evaluations;
  const auto ps = run_all(s, o.tasks, searched);
  const auto bs = run_all(s, o.tasks, g);
  double f = 0.0;
  for (std::size_t i = 0; i < o.tasks.size(); ++i) {
    TaskComparison c{o.tasks[i].name, o.tasks[i].unit, pi_runs[i], ps[i], bs[i], 0.0};
    c.improvement = pi_runs[i].rms > 0.0 ? 1.0 - bs[i].rms / pi_runs[i].rms : 0.0;
    f += bs[i].rms / std::max(pi_runs[i].rms, 1e-12);
    r.tasks.push_back(std::move(c));
  }
  r.objective = o.tasks.empty() ? 0.0 : f / static_cast<double>(o.tasks.size());
  r.rest_moving_fraction = worst_rest(s, g, o);
  r.rest_ok = r.rest_moving_fraction <= o.oscillation_moving_fraction;
  return r;
}

}  // namespace

PiRule pi_75_rule(const sim::FineMotionSetup& s, const BaseSensorTuningOptions& o) {
  PiRule r;
  r.critical.k_p = onset(s, o, 100.0, 1e8, [](double kp) { return sim::PiGains{kp, 0.0}; }, r.rest_tests);
  if (r.critical.k_p == 0.0) return r;
  r.gains.k_p = o.rule_fraction * r.critical.k_p;
  const double kp = r.gains.k_p;
  r.critical.k_i = onset(s, o, 1.0, 1e8, [kp](double ki) { return sim::PiGains{kp, ki}; }, r.rest_tests);
  if (r.critical.k_i == 0.0) return r;
  r.gains.k_i = o.rule_fraction * r.critical.k_i;
  r.found = true;
  return r;
}

BaseSensorTuningResult tune_base_sensor(const sim::FineMotionSetup& s, const BaseSensorTuningOptions& o) {
  const PiRule rule = pi_75_rule(s, o);
  say(o, fmt::format("PI by the 75 % rule: k_p {:.4g} counts/rad, k_i {:.4g} counts/(rad s) (onset {:.4g}, {:.4g})",
                     rule.gains.k_p, rule.gains.k_i, rule.critical.k_p, rule.critical.k_i));
  std::vector<sim::TaskRun> pi_runs;
  const auto ref = rule_rms(s, o, rule, pi_runs);
  int evaluations = 0;
  const sim::PiGains searched = search_pi(s, o, rule, ref, evaluations);
  say(o, fmt::format("PI by search: k_p {:.4g}, k_i {:.4g} ({} evaluations)", searched.k_p, searched.k_i, evaluations));

  Problem pb{&s, &o, ref, false, 0, 1e300, {}};
  const std::vector<double> lo{std::log10(o.lower.P), std::log10(o.lower.I), std::log10(o.lower.g)};
  const std::vector<double> hi{std::log10(o.upper.P), std::log10(o.upper.I), std::log10(o.upper.g)};
  // The start: the best few of a screened log grid over the box.
  const auto decode = [&s](const double* x) {
    return sim::from_loop(s, {std::pow(10.0, x[0]), std::pow(10.0, x[1]), std::pow(10.0, x[2])});
  };
  const int n = std::max(1, o.grid_points);
  for (const auto& x : screen(s, o, ref, grid(lo, hi, n), decode, 4)) pb.eval(x.data());
  // And the searched PI with the least velocity feedback the bounds allow: with tau_est near
  // zero, as while stuck, Eq. 8 is then that PI, so that the search starts no worse than it.
  {
    const double x[3] = {std::clamp(std::log10(searched.k_p), lo[0], hi[0]),
                         std::clamp(std::log10(std::max(searched.k_i, 1e-300)), lo[1], hi[1]), lo[2]};
    pb.eval(x);
  }
  say(o, fmt::format("base sensor: grid of {} points screened, best start {:.4f}", n * n * n, pb.best_f));
  const int before = pb.evaluations;
  subplex(pb, pb.best_x, lo, hi, o.local_evaluations);
  say(o, fmt::format("base sensor: Subplex {} evaluations, objective {:.4f}", pb.evaluations - before, pb.best_f));
  evaluations += pb.evaluations;
  const sim::BaseSensorTuning g = decode(pb.best_x.data());
  return report(s, o, rule, pi_runs, searched, g, evaluations);
}

BaseSensorTuningResult evaluate_base_sensor(const sim::FineMotionSetup& s, const sim::BaseSensorTuning& g,
                                            const BaseSensorTuningOptions& o) {
  const PiRule rule = pi_75_rule(s, o);
  std::vector<sim::TaskRun> pi_runs;
  const auto ref = rule_rms(s, o, rule, pi_runs);
  int evaluations = 0;
  const sim::PiGains searched = search_pi(s, o, rule, ref, evaluations);
  return report(s, o, rule, pi_runs, searched, g, evaluations);
}

}  // namespace loopsmith::design
