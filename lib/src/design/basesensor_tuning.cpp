#include "loopsmith/design/basesensor_tuning.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <type_traits>

#include <fmt/format.h>

#include "detail/nlopt_problem.hpp"
#include "detail/parallel.hpp"

namespace loopsmith::design {

namespace {

// What every simulation of one tuning shares: the arm, the options, and each task's reference,
// computed once (the circle's is half the cost of a run).
struct Context {
  const sim::FineMotionSetup& s;
  const BaseSensorTuningOptions& o;
  std::vector<std::vector<Eigen::Vector3d>> refs;
  Context(const sim::FineMotionSetup& setup, const BaseSensorTuningOptions& options) : s(setup), o(options) {
    for (const auto& t : o.tasks) refs.push_back(sim::task_reference(s, t));
  }
  template <class Gains>
  sim::TaskRun run(std::size_t task, const Gains& g) const {
    return sim::run_task(s, o.tasks[task], refs[task], g);
  }
};

// Runs every task with gains g, the longest first, on the machine's cores.
template <class Gains>
std::vector<sim::TaskRun> run_all(const Context& c, const Gains& g) {
  const auto& tasks = c.o.tasks;
  std::vector<sim::TaskRun> out(tasks.size());
  std::vector<std::size_t> order(tasks.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return tasks[a].duration_s > tasks[b].duration_s; });
  analysis::detail::parallel_each(order.size(), [&](std::size_t k) { out[order[k]] = c.run(order[k], g); });
  return out;
}

// The mean over the tasks of RMS error / the rule PI's: the objective.
double mean_ratio(const std::vector<sim::TaskRun>& runs, const std::vector<double>& ref) {
  double f = 0.0;
  for (std::size_t i = 0; i < runs.size(); ++i) f += runs[i].rms / ref[i];
  return runs.empty() ? 0.0 : f / static_cast<double>(runs.size());
}

// The optimizers' coordinates: log10 of the PI's gains, and of the base sensor's P, I, g.
model::PiGains decode_pi(const sim::FineMotionSetup&, const double* x) {
  return {std::pow(10.0, x[0]), std::pow(10.0, x[1])};
}
model::BaseSensorTuning decode_bs(const sim::FineMotionSetup& s, const double* x) {
  return sim::from_loop(s, {std::pow(10.0, x[0]), std::pow(10.0, x[1]), std::pow(10.0, x[2])});
}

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
    if constexpr (std::is_same_v<Gains, model::PiGains>) break;  // PI does not read the base sensor
  }
  return worst;
}

// Raises gain(level) from `from` by factors of 1.25 until the joint oscillates at rest, then
// bisects (log scale) the bracket to 1 %. Returns the level found, 0 when none up to `to`.
template <class Make>
double onset(const sim::FineMotionSetup& s, const BaseSensorTuningOptions& o, double from, double to, Make make) {
  const auto osc = [&](double level) {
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

// One search: the objective in the coordinates `decode` reads, and the best point seen.
template <class Decode>
struct TuningProblem {
  const Context& c;
  const std::vector<double>& ref;  // the rule PI's RMS, per task
  Decode decode;
  unsigned dims;
  int evaluations = 0;
  double best_f = 1e300;
  std::vector<double> best_x;

  TuningProblem(const Context& context, const std::vector<double>& rule_rms, Decode d, unsigned n)
      : c(context), ref(rule_rms), decode(d), dims(n) {}

  double eval(const double* x) {
    ++evaluations;
    const auto g = decode(c.s, x);
    const double rest = worst_rest(c.s, g, c.o);
    const double f = rest > c.o.oscillation_moving_fraction ? 10.0 + rest : mean_ratio(run_all(c, g), ref);
    if (f < best_f) {
      best_f = f;
      best_x.assign(x, x + dims);
    }
    return f;
  }
};

template <class Decode>
void subplex(TuningProblem<Decode>& pb, std::vector<double> x, const std::vector<double>& lo, const std::vector<double>& hi,
             int evaluations) {
  detail::NloptProblem l(nlopt::LN_SBPLX, static_cast<unsigned>(x.size()));
  l.opt().set_lower_bounds(lo);
  l.opt().set_upper_bounds(hi);
  l.set_objective([&pb](const double* v) { return pb.eval(v); });
  l.opt().set_maxeval(evaluations);
  l.opt().set_xtol_abs(1e-3);  // 0.2 % in a gain
  l.opt().set_initial_step(std::vector<double>(x.size(), 0.3));
  double f = 0.0;
  l.minimize(x, f);  // whatever the stop, the best point is kept by pb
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
std::vector<std::vector<double>> screen(const Context& c, const std::vector<double>& ref,
                                        const std::vector<std::vector<double>>& pts, Decode decode, std::size_t keep) {
  const auto& tasks = c.o.tasks;
  std::vector<std::size_t> short_tasks;
  for (std::size_t i = 0; i < tasks.size(); ++i)
    if (tasks[i].duration_s <= 60.0) short_tasks.push_back(i);
  if (short_tasks.empty())
    for (std::size_t i = 0; i < tasks.size(); ++i) short_tasks.push_back(i);
  std::vector<double> score(pts.size(), 1e300);
  analysis::detail::parallel_each(pts.size(), [&](std::size_t k) {
    const auto g = decode(c.s, pts[k].data());
    if (worst_rest(c.s, g, c.o) > c.o.oscillation_moving_fraction) return;
    double f = 0.0;
    for (std::size_t i : short_tasks) f += c.run(i, g).rms / ref[i];
    score[k] = f / static_cast<double>(short_tasks.size());
  });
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

std::vector<double> rule_rms(const std::vector<sim::TaskRun>& runs) {
  std::vector<double> r;
  for (const auto& t : runs) r.push_back(std::max(t.rms, 1e-12));
  return r;
}

model::PiGains search_pi(const Context& c, const PiRule& rule, const std::vector<double>& ref, int& evaluations) {
  TuningProblem pb{c, ref, decode_pi, 2};
  const std::vector<double> lo{2.0, 0.0}, hi{7.0, 8.0};
  std::vector<double> x{std::log10(std::max(rule.gains.k_p, 1.0)), std::log10(std::max(rule.gains.k_i, 1.0))};
  for (std::size_t i = 0; i < 2; ++i) x[i] = std::clamp(x[i], lo[i], hi[i]);
  pb.eval(x.data());
  // And the best of a log grid over the box, screened (the rule's point need not be near the
  // best PI's).
  for (const auto& p : screen(c, ref, grid(lo, hi, c.o.pi_grid_points), decode_pi, 3)) pb.eval(p.data());
  subplex(pb, pb.best_x, lo, hi, c.o.pi_search_evaluations);
  evaluations += pb.evaluations;
  return decode_pi(c.s, pb.best_x.data());
}

BaseSensorTuningResult report(const Context& c, PiRule rule, const std::vector<sim::TaskRun>& pi_runs,
                              const model::PiGains& searched, const model::BaseSensorTuning& g, int evaluations) {
  BaseSensorTuningResult r;
  r.pi_rule = rule;
  r.pi_searched = searched;
  r.gains = g;
  r.evaluations = evaluations;
  const auto ps = run_all(c, searched);
  const auto bs = run_all(c, g);
  for (std::size_t i = 0; i < c.o.tasks.size(); ++i) {
    TaskComparison t{c.o.tasks[i].name, c.o.tasks[i].unit, pi_runs[i], ps[i], bs[i], 0.0};
    t.improvement = pi_runs[i].rms > 0.0 ? 1.0 - bs[i].rms / pi_runs[i].rms : 0.0;
    r.tasks.push_back(std::move(t));
  }
  r.objective = mean_ratio(bs, rule_rms(pi_runs));
  r.rest_moving_fraction = worst_rest(c.s, g, c.o);
  r.rest_ok = r.rest_moving_fraction <= c.o.oscillation_moving_fraction;
  return r;
}

// The references both tune_base_sensor and evaluate_base_sensor report against: the rule's PI,
// its runs, and the searched PI.
struct PiReferences {
  PiRule rule;
  std::vector<sim::TaskRun> runs;
  std::vector<double> rms;
  model::PiGains searched;
  int evaluations = 0;
};

PiReferences pi_references(const Context& c) {
  PiReferences p;
  p.rule = pi_75_rule(c.s, c.o);
  say(c.o, fmt::format("PI by the 75 % rule: k_p {:.4g} counts/rad, k_i {:.4g} counts/(rad s) (onset {:.4g}, {:.4g})",
                       p.rule.gains.k_p, p.rule.gains.k_i, p.rule.critical.k_p, p.rule.critical.k_i));
  p.runs = run_all(c, p.rule.gains);
  p.rms = rule_rms(p.runs);
  p.searched = search_pi(c, p.rule, p.rms, p.evaluations);
  say(c.o, fmt::format("PI by search: k_p {:.4g}, k_i {:.4g} ({} evaluations)", p.searched.k_p, p.searched.k_i,
                       p.evaluations));
  return p;
}

}  // namespace

PiRule pi_75_rule(const sim::FineMotionSetup& s, const BaseSensorTuningOptions& o) {
  PiRule r;
  r.critical.k_p = onset(s, o, 100.0, 1e8, [](double kp) { return model::PiGains{kp, 0.0}; });
  if (r.critical.k_p == 0.0) return r;
  r.gains.k_p = o.rule_fraction * r.critical.k_p;
  const double kp = r.gains.k_p;
  r.critical.k_i = onset(s, o, 1.0, 1e8, [kp](double ki) { return model::PiGains{kp, ki}; });
  if (r.critical.k_i == 0.0) return r;
  r.gains.k_i = o.rule_fraction * r.critical.k_i;
  r.found = true;
  return r;
}

BaseSensorTuningResult tune_base_sensor(const sim::FineMotionSetup& s, const BaseSensorTuningOptions& o) {
  const Context c(s, o);
  const PiReferences pi = pi_references(c);

  TuningProblem pb{c, pi.rms, decode_bs, 3};
  const std::vector<double> lo{std::log10(o.lower.P), std::log10(o.lower.I), std::log10(o.lower.g)};
  const std::vector<double> hi{std::log10(o.upper.P), std::log10(o.upper.I), std::log10(o.upper.g)};
  // The start: the best few of a screened log grid over the box.
  const int n = std::max(1, o.grid_points);
  for (const auto& x : screen(c, pi.rms, grid(lo, hi, n), decode_bs, 4)) pb.eval(x.data());
  // And the searched PI with the least velocity feedback the bounds allow: with tau_est near
  // zero, as while stuck, Eq. 8 is then that PI, so that the search starts no worse than it.
  {
    const double x[3] = {std::clamp(std::log10(pi.searched.k_p), lo[0], hi[0]),
                         std::clamp(std::log10(std::max(pi.searched.k_i, 1e-300)), lo[1], hi[1]), lo[2]};
    pb.eval(x);
  }
  say(o, fmt::format("base sensor: grid of {} points screened, best start {:.4f}", n * n * n, pb.best_f));
  const int before = pb.evaluations;
  subplex(pb, pb.best_x, lo, hi, o.local_evaluations);
  say(o, fmt::format("base sensor: Subplex {} evaluations, objective {:.4f}", pb.evaluations - before, pb.best_f));
  return report(c, pi.rule, pi.runs, pi.searched, decode_bs(s, pb.best_x.data()), pi.evaluations + pb.evaluations);
}

BaseSensorTuningResult evaluate_base_sensor(const sim::FineMotionSetup& s, const model::BaseSensorTuning& g,
                                            const BaseSensorTuningOptions& o) {
  const Context c(s, o);
  const PiReferences pi = pi_references(c);
  return report(c, pi.rule, pi.runs, pi.searched, g, pi.evaluations);
}

}  // namespace loopsmith::design
