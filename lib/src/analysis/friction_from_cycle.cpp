#include "loopsmith/analysis/friction_from_cycle.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <numbers>
#include <vector>

#include "loopsmith/error.hpp"
#include "loopsmith/model/nonlinearity.hpp"
#include "detail/parallel.hpp"
#include "oscillation.hpp"

namespace loopsmith::analysis {

HuntingCycle measure_hunting(const std::vector<double>& y, double T, const std::string& source) {
  if (!(T > 0.0) || y.size() < 16) throw InputError(source, 0, "too short a log to measure a hunting cycle");
  const std::vector<double> tail(y.begin() + static_cast<std::ptrdiff_t>(y.size() / 2), y.end());
  const detail::Oscillation o = detail::oscillation_of(tail);
  if (!(o.half_range > 0.0)) throw InputError(source, 0, "the joint does not move in the log's second half: no hunting cycle");
  if (o.ups.size() < 5)
    throw InputError(source, 0,
                     fmt::format("{} whole periods in the log's second half: a hunting cycle is measured over at least 4",
                                 o.ups.size() < 1 ? 0 : o.ups.size() - 1));
  HuntingCycle c;
  c.periods = static_cast<int>(o.amplitudes.size());
  double sum = 0.0;
  for (double a : o.amplitudes) sum += a;
  c.joint_amplitude_rad = sum / c.periods;
  const auto [least, most] = std::minmax_element(o.amplitudes.begin(), o.amplitudes.end());
  c.amplitude_spread = (*most - *least) / c.joint_amplitude_rad;
  // A cycle still growing or dying out is not the one the friction settles into: the first and
  // the last third of the periods agree within 5 % (a settled stick-slip cycle repeats to a
  // fraction of that; one quantized, to a count).
  if (std::abs(o.last_third - o.first_third) > 0.05 * std::max(o.first_third, o.last_third))
    throw InputError(source, 0,
                     fmt::format("the oscillation is not settled: its amplitude goes from {:.4g} to {:.4g} mrad over the "
                                 "log's second half (a hunting cycle repeats): log a longer hunt",
                                 o.first_third * 1e3, o.last_third * 1e3));
  c.w_rad_s = 2.0 * std::numbers::pi / (o.period_samples() * T);
  return c;
}

double held_reference(const std::vector<double>& r, const std::string& source) {
  if (r.empty()) throw InputError(source, 0, "no reference r to hold");
  const auto tail = r.begin() + static_cast<std::ptrdiff_t>(r.size() / 2);
  const auto [least, most] = std::minmax_element(tail, r.end());
  if (!(*most - *least <= 1e-12 * std::max(1.0, std::abs(*most))) || !std::isfinite(*most))
    throw InputError(source, 0,
                     fmt::format("the reference r moves over the log's second half ({:.6g} to {:.6g} rad): a hunting cycle "
                                 "is measured with the joint held at one position",
                                 *least, *most));
  return r.back();
}

namespace {

// The loop's settled cycle with the element (d, r), from the describing function's stable cycle
// (the largest, where there are several); not found where there is none or the loop comes to rest.
ExactCycle cycle_at(const model::Compensator& comp, const lti::TransferFunction& plant, double d, double r,
                    const CycleSimOptions& so) {
  const auto element = model::make_stick_slip(d, r);
  const auto found = find_limit_cycles(*element, make_loop(comp.tf, plant, 1.0 / so.sample_rate_hz, so.input_delay_s), {});
  const LimitCycle* pick = nullptr;
  for (const auto& c : found.cycles)
    if (c.stable) pick = &c;
  if (!pick) return {};
  return simulate_cycle(comp, plant, *element, *pick, so);
}

// The solve on the joint's own cycle (no resolver in the loop): the scan, then d and r refined
// until the loop's cycle is the measured one to 0.2 %; as a start (`nearest_will_do`), the
// nearest the refinements came where they do not get there.
FrictionFromCycle solve_on_joint(const model::Compensator& comp, const lti::TransferFunction& plant,
                                 const HuntingCycle& m, const CycleSimOptions& so, bool nearest_will_do = false) {
  const double tol_a = 2e-3, tol_w = 2e-3;
  FrictionFromCycle out;
  // The scan, at a deflection of the measured cycle's order.
  const double d0 = 0.5 * m.joint_amplitude_rad;
  for (const double r : {1.05, 1.2, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 7.0, 10.0}) {
    const ExactCycle c = cycle_at(comp, plant, d0, r, so);
    if (c.found && c.joint_amplitude_rad > 0.0) out.scan.push_back({r, c.w_rad_s, c.joint_amplitude_rad / d0});
  }
  if (out.scan.size() < 2)
    throw NumericalError("no ratio from 1.05 to 10 gives this loop a settled stick-slip cycle: the hunting cannot be "
                         "this friction's");
  // The first pair of scanned ratios around the measured frequency.
  std::size_t k = 0;
  while (k + 1 < out.scan.size() &&
         (out.scan[k].w_rad_s - m.w_rad_s) * (out.scan[k + 1].w_rad_s - m.w_rad_s) > 0.0)
    ++k;
  if (k + 1 >= out.scan.size()) {
    const auto [lo, hi] = std::minmax_element(out.scan.begin(), out.scan.end(),
                                              [](const auto& a, const auto& b) { return a.w_rad_s < b.w_rad_s; });
    throw NumericalError(fmt::format("the hunting cycle's {:.4g} rad/s is outside what stick-slip friction gives this "
                                     "loop ({:.4g} to {:.4g} rad/s for stiction ratios {:g} to {:g})",
                                     m.w_rad_s, lo->w_rad_s, hi->w_rad_s, out.scan.front().ratio, out.scan.back().ratio));
  }
  // Refine: r by regula falsi on the frequency inside the bracket, d by the amplitude's ratio.
  double r_lo = out.scan[k].ratio, r_hi = out.scan[k + 1].ratio;
  double w_lo = out.scan[k].w_rad_s - m.w_rad_s, w_hi = out.scan[k + 1].w_rad_s - m.w_rad_s;
  double r = r_lo - w_lo * (r_hi - r_lo) / (w_hi - w_lo);
  const double a_k = out.scan[k].joint_amplitude_per_deflection, a_k1 = out.scan[k + 1].joint_amplitude_per_deflection;
  double d = m.joint_amplitude_rad / (a_k + (a_k1 - a_k) * (r - r_lo) / (r_hi - r_lo));
  double best_err = INFINITY;
  std::string nearest;
  for (int it = 0; it < 24; ++it) {
    const ExactCycle c = cycle_at(comp, plant, d, r, so);
    if (!c.found || !(c.joint_amplitude_rad > 0.0))
      throw NumericalError(fmt::format("the loop comes to rest with friction d = {:.4g} mrad, r = {:.4g} while refining the "
                                       "hunting cycle's friction",
                                       d * 1e3, r));
    const double ew = c.w_rad_s / m.w_rad_s - 1.0, ea = c.joint_amplitude_rad / m.joint_amplitude_rad - 1.0;
    if (std::abs(ew) <= tol_w && std::abs(ea) <= tol_a) {
      out.coulomb_deflection_rad = d;
      out.stiction_ratio = r;
      out.cycle = c;
      return out;
    }
    if (std::max(std::abs(ew), std::abs(ea)) < best_err) {
      best_err = std::max(std::abs(ew), std::abs(ea));
      out.coulomb_deflection_rad = d;
      out.stiction_ratio = r;
      out.cycle = c;
      nearest = fmt::format("d = {:.4g} mrad, r = {:.4g} gives {:.4g} mrad at {:.4g} rad/s", d * 1e3, r,
                            c.joint_amplitude_rad * 1e3, c.w_rad_s);
    }
    const double w = c.w_rad_s - m.w_rad_s;
    ((w > 0.0) == (w_lo > 0.0) ? r_lo : r_hi) = r;
    ((w > 0.0) == (w_lo > 0.0) ? w_lo : w_hi) = w;
    d *= m.joint_amplitude_rad / c.joint_amplitude_rad;
    r = it % 3 == 2 ? 0.5 * (r_lo + r_hi) : r_lo - w_lo * (r_hi - r_lo) / (w_hi - w_lo);
  }
  if (nearest_will_do) return out;
  throw NumericalError(fmt::format(
      "no friction found reproduces the hunting cycle ({:.4g} mrad at {:.4g} rad/s) to {:.2g} % in amplitude and {:.2g} % "
      "in frequency in 24 refinements; the nearest: {}",
      m.joint_amplitude_rad * 1e3, m.w_rad_s, 100.0 * tol_a, 100.0 * tol_w, nearest));
}

// Read through a resolver the loop's cycle moves by steps with d and r (measured on Table 1 under
// Eq. 1's gain file: a 5-count cycle stays 5 counts while d moves 10 %, its frequency jumps by 3 %
// between frictions 5 % apart), so no refinement converges on it and the log tells the friction
// only to a region. The region: every friction on a grid of 4 % steps about the joint's solve
// (the log's reading taken for the joint) whose loop, read as the log reads it, has the log's
// cycle: amplitude within a quarter of a count, frequency within 2 %, under one of those jumps
// (measured on 20 logs of 1.9 to 5.1 counts: with 0.5 % the matches were islands and 11 of 18
// regions missed the truth, with 2 % 1 of 17 did, by 1 %). The estimate is the match nearest the
// region's centre (its cycle is the log's), the extent the region's, half a step wider each way
// (r's not under 1, the element's bound). A region reaching the grid's edge is searched again
// about its centre (twice at most), then refused: the cycle does not tell the friction.
FrictionFromCycle solve_through_resolver(const model::Compensator& comp, const lti::TransferFunction& plant,
                                         const HuntingCycle& m, const CycleSimOptions& so, double count) {
  CycleSimOptions smooth = so;
  smooth.resolver_bits = 0;
  smooth.noise_rad = 0.0;
  FrictionFromCycle out = solve_on_joint(comp, plant, m, smooth, true);
  constexpr int kHalf = 9;
  const double step = std::log(1.04);
  const double tol_a = 0.25 * count / m.joint_amplitude_rad, tol_w = 0.02;
  double ln_d = std::log(out.coulomb_deflection_rad), ln_r = std::log(out.stiction_ratio);
  struct Point {
    double d = 0.0, r = 0.0, misfit = INFINITY;
    int i = 0, j = 0;
    ExactCycle cycle;
  };
  std::string nearest;
  for (int pass = 0; pass < 3; ++pass) {
    std::vector<Point> grid;
    for (int i = -kHalf; i <= kHalf; ++i)
      for (int j = -kHalf; j <= kHalf; ++j) {
        Point p{std::exp(ln_d + i * step), std::exp(ln_r + j * step), INFINITY, i, j, {}};
        if (p.r > 1.0) grid.push_back(p);
      }
    detail::parallel_each(grid.size(), [&](std::size_t k) {
      Point& p = grid[k];
      p.cycle = cycle_at(comp, plant, p.d, p.r, so);
      if (p.cycle.found && p.cycle.read_amplitude_rad > 0.0 && p.cycle.read_w_rad_s > 0.0)
        p.misfit = std::max(std::abs(p.cycle.read_amplitude_rad / m.joint_amplitude_rad - 1.0) / tol_a,
                            std::abs(p.cycle.read_w_rad_s / m.w_rad_s - 1.0) / tol_w);
    });
    std::vector<const Point*> match;
    const Point* closest = &grid.front();
    for (const Point& p : grid) {
      if (p.misfit <= 1.0) match.push_back(&p);
      if (p.misfit < closest->misfit) closest = &p;
    }
    if (match.empty()) {
      if (std::isfinite(closest->misfit))
        nearest = fmt::format("; the nearest: d = {:.4g} mrad, r = {:.4g} reads {:.4g} mrad at {:.4g} rad/s", closest->d * 1e3,
                              closest->r, closest->cycle.read_amplitude_rad * 1e3, closest->cycle.read_w_rad_s);
      break;
    }
    double cd = 0.0, cr = 0.0;
    bool edge = false;
    for (const Point* p : match) {
      cd += std::log(p->d) / static_cast<double>(match.size());
      cr += std::log(p->r) / static_cast<double>(match.size());
      edge = edge || std::abs(p->i) == kHalf || std::abs(p->j) == kHalf;
    }
    if (edge && pass < 2) {
      ln_d = cd, ln_r = cr;
      continue;
    }
    if (edge)
      throw NumericalError(fmt::format(
          "read through the resolver ({:.4g} mrad a count), the hunting cycle ({:.4g} mrad at {:.4g} rad/s) is the loop's "
          "with friction over more than 40 % either way of d = {:.4g} mrad, r = {:.4g}: the cycle does not tell the friction",
          count * 1e3, m.joint_amplitude_rad * 1e3, m.w_rad_s, std::exp(cd) * 1e3, std::exp(cr)));
    const auto distance = [&](const Point* p) { return std::hypot(std::log(p->d) - cd, std::log(p->r) - cr); };
    const Point* pick = *std::min_element(match.begin(), match.end(),
                                          [&](const Point* a, const Point* b) { return distance(a) < distance(b); });
    FrictionFromCycle::Region region;
    region.coulomb_low_rad = region.ratio_low = INFINITY;
    for (const Point* p : match) {
      region.coulomb_low_rad = std::min(region.coulomb_low_rad, p->d);
      region.coulomb_high_rad = std::max(region.coulomb_high_rad, p->d);
      region.ratio_low = std::min(region.ratio_low, p->r);
      region.ratio_high = std::max(region.ratio_high, p->r);
    }
    const double half = std::exp(0.5 * step);
    region.coulomb_low_rad /= half, region.coulomb_high_rad *= half;
    region.ratio_low = std::max(1.0, region.ratio_low / half), region.ratio_high *= half;
    region.matches = static_cast<int>(match.size());
    region.count_rad = count;
    out.coulomb_deflection_rad = pick->d;
    out.stiction_ratio = pick->r;
    out.cycle = pick->cycle;
    out.region = region;
    return out;
  }
  throw NumericalError(fmt::format(
      "read through the resolver ({:.4g} mrad a count), no friction within 40 % of d = {:.4g} mrad, r = {:.4g} (the solve "
      "on the joint's own cycle) gives the loop the hunting cycle ({:.4g} mrad at {:.4g} rad/s) to a quarter of a count "
      "and 2 % in frequency{}",
      count * 1e3, out.coulomb_deflection_rad * 1e3, out.stiction_ratio, m.joint_amplitude_rad * 1e3, m.w_rad_s, nearest));
}

}  // namespace

FrictionFromCycle friction_from_cycle(const model::Compensator& comp, const lti::TransferFunction& plant,
                                      const HuntingCycle& m, const CycleSimOptions& so) {
  if (!(m.joint_amplitude_rad > 0.0 && m.w_rad_s > 0.0))
    throw UsageError("friction_from_cycle: the measured cycle needs a positive amplitude and frequency");
  if (!(so.sample_rate_hz > 0.0)) throw UsageError("friction_from_cycle: the loop's sample rate is needed");
  const double count = resolver_count_rad(so.resolver_bits);
  if (count > 0.0 && m.joint_amplitude_rad < kCountsForFriction * count)
    throw UsageError(fmt::format("the hunting cycle ({:.4g} mrad, {:.3g} counts of {:.4g} mrad) is under {:g} resolver counts: "
                                 "a reading of one count is a joint anywhere from half a count to one and a half, the "
                                 "quantizer dominates it, the friction cannot be read from it",
                                 m.joint_amplitude_rad * 1e3, m.joint_amplitude_rad / count, count * 1e3, kCountsForFriction));
  return count > 0.0 ? solve_through_resolver(comp, plant, m, so, count) : solve_on_joint(comp, plant, m, so);
}

FrictionAgreement compare_friction(const FrictionFromCycle& found, const model::PlantFriction& set, double tolerance) {
  FrictionAgreement a;
  a.plant_set = set;
  const double d = set.coulomb_deflection_rad, r = set.stiction_ratio;
  if (const auto& g = found.region) {
    a.agrees = g->coulomb_low_rad <= d && d <= g->coulomb_high_rad && g->ratio_low <= r && r <= g->ratio_high;
    a.verdict = fmt::format("the plant set's friction (d = {:.4g} mrad, r = {:.4g}) is {} the region the hunting log tells "
                            "(d {:.4g} to {:.4g} mrad, r {:.4g} to {:.4g})",
                            d * 1e3, r, a.agrees ? "inside" : "NOT inside", g->coulomb_low_rad * 1e3,
                            g->coulomb_high_rad * 1e3, g->ratio_low, g->ratio_high);
    return a;
  }
  const double ed = d / found.coulomb_deflection_rad - 1.0, er = r / found.stiction_ratio - 1.0;
  a.agrees = std::abs(ed) <= tolerance && std::abs(er) <= tolerance;
  a.verdict = fmt::format("the plant set's friction (d = {:.4g} mrad, r = {:.4g}) against the hunting log's: d {:+.1f} %, r "
                          "{:+.1f} %, {} {:g} %",
                          d * 1e3, r, 100.0 * ed, 100.0 * er, a.agrees ? "within" : "NOT within", 100.0 * tolerance);
  return a;
}

HuntingCheck check_hunting(const LimitCycleCase& c, const HuntingCycle& measured, double log_quantum_rad, bool at_log_reference,
                           double tolerance) {
  if (!c.joint_output)
    throw UsageError(fmt::format("{}: the element {} does not move the joint: no joint cycle to check against a log", c.plant,
                                 c.element));
  HuntingCheck h;
  h.measured = measured;
  h.log_quantum_rad = log_quantum_rad;
  h.at_log_reference = at_log_reference;
  h.tolerance = tolerance;
  // Both sides as the log reads the joint: the simulated loop's reading (resolver, noise),
  // measured as the log is. Under 2 counts (half the reading's peak-to-peak) the quantizer
  // dominates: the joint's own amplitude may be under one count, and the loop has several
  // cycles, which one it hunts in set by how it came to rest (Table 1 plant 4 under Eq. 1 at
  // d = 3 mrad, r = 2.5, 1.8-1.9 counts: 1.18 rad/s after a 2 deg step, 1.24 after 5 deg).
  const double A = measured.joint_amplitude_rad;
  const double least = at_log_reference ? kCountsForCheck : kCountsForCheckWithoutReference;
  if (log_quantum_rad > 0.0 && A < least * log_quantum_rad) {
    h.quantizer_dominates = true;
    h.verdict = fmt::format("the log's cycle ({:.4g} mrad, {:.3g} counts of {:.4g} mrad) is under {:g} count{}: the quantizer "
                            "dominates it, and no prediction is checked{}",
                            A * 1e3, A / log_quantum_rad, log_quantum_rad * 1e3, least, least == 1.0 ? "" : "s",
                            at_log_reference ? "" : " (a log with its reference r is checked down to one)");
    return h;
  }
  for (const LimitCycle& l : c.result.cycles) {
    if (!l.simulated) throw UsageError("check_hunting: the cycles were not simulated (LimitCycleAnalysisOptions::simulate)");
    if (!l.simulated->found || !(l.simulated->read_amplitude_rad > 0.0)) continue;
    if (!h.predicted || std::abs(l.simulated->read_amplitude_rad - A) < std::abs(h.predicted->read_amplitude_rad - A))
      h.predicted = *l.simulated;
  }
  if (!h.predicted) {
    h.verdict = fmt::format("the log hunts ({:.4g} mrad at {:.4g} rad/s) but the loop as simulated comes to rest{}", A * 1e3,
                            measured.w_rad_s, c.result.cycles.empty() ? " (no cycle predicted)" : "");
    return h;
  }
  h.amplitude_error = h.predicted->read_amplitude_rad / A - 1.0;
  h.frequency_error = h.predicted->read_w_rad_s / measured.w_rad_s - 1.0;
  h.passed = std::abs(h.amplitude_error) <= tolerance && std::abs(h.frequency_error) <= tolerance;
  h.verdict = fmt::format("predicted {:.4g} mrad at {:.4g} rad/s against the log's {:.4g} mrad at {:.4g} rad/s: amplitude {:+.1f} %, "
                          "frequency {:+.1f} %, {} {:g} %",
                          h.predicted->read_amplitude_rad * 1e3, h.predicted->read_w_rad_s, A * 1e3, measured.w_rad_s,
                          100.0 * h.amplitude_error, 100.0 * h.frequency_error, h.passed ? "within" : "NOT within",
                          100.0 * tolerance);
  return h;
}

}  // namespace loopsmith::analysis
