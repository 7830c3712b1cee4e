// Tuning P + base-sensor control ([MFBS] Eqs. 8-9) against PI on the simulated Titan II's
// fine-motion tasks (sim/fine_motion.hpp), as the paper compared them (Tables 1-3).
//
// PI by the paper's rule: "gains tuned to be at 75 % of the level causing structural
// oscillation". In simulation: the proportional gain is raised (integral off) until the joint,
// held at rest after a small step, oscillates; then the integral gain, with k_p at 75 % of its
// level, until it oscillates again; each gain is set at 75 % of the level found (bracketed,
// then bisected on a log scale).
//
// Oscillating at rest: a structural oscillation keeps the joint moving, while friction hunting
// (stick, build pressure, slip: what every controller with integral action does here on a
// quantized resolver) leaves it stuck most of the time. The joint oscillates when it slips in
// more than `oscillation_moving_fraction` of the window's periods.
//
// P + base sensor: NLopt's Subplex (bounded, derivative-free, deterministic) on log P, log I,
// log g (sim::BaseSensorLoop: the loop's own coordinates, which K_p, K_ff, K_int mix) from the
// best few of a log grid over the bounds (screened on the short tasks: a minute or less) and of
// the searched PI, each then scored on every task; the objective is the mean over
// the tasks of RMS error / the rule-PI's RMS error on that task (so that degrees and mm weigh
// alike), with the constraint that the joint does not oscillate at rest, with and without each
// task's payload and for three realizations of the sensor noise (a point that breaks it scores 10 + its moving fraction: worse than any that
// keeps it, graded to lead back).
// The searched PI, the best PI the same objective and constraint allow (Subplex from the best
// of the rule's gains and a screened log grid), is reported beside both.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "loopsmith/sim/fine_motion.hpp"

namespace loopsmith::design {

struct BaseSensorTuningOptions {
  std::vector<sim::FineMotionTask> tasks = sim::paper_tasks();
  sim::RestTest rest;                       ///< the oscillation test (its payload is set per variant)
  double oscillation_moving_fraction = 0.5; ///< above: oscillating
  int rest_seeds = 3;                       ///< noise realizations the rest test is run with
  double rule_fraction = 0.75;              ///< the paper's 75 %
  sim::BaseSensorLoop lower{1.0e3, 1.0, 0.01};   ///< bounds, in the loop's coordinates
  sim::BaseSensorLoop upper{1.0e7, 1.0e8, 100.0};
  int grid_points = 7;             ///< per coordinate, log spaced, screened for the start
  int pi_grid_points = 10;         ///< the same for the searched PI
  int local_evaluations = 150;     ///< Subplex, base sensor
  int pi_search_evaluations = 80;  ///< Subplex, searched PI
  std::function<void(const std::string&)> progress;  ///< a line now and then; optional
};

struct PiRule {
  bool found = false;       ///< both levels found within 1e2..1e8
  model::PiGains critical;    ///< the levels at which the joint starts to oscillate
  model::PiGains gains;       ///< 75 % of them
};

struct TaskComparison {
  std::string name, unit;
  sim::TaskRun pi, pi_searched, bs;
  double improvement = 0.0;  ///< 1 - bs.rms / pi.rms
};

struct BaseSensorTuningResult {
  PiRule pi_rule;
  model::PiGains pi_searched;
  model::BaseSensorTuning gains;
  bool rest_ok = false;                  ///< the base-sensor gains keep the joint at rest
  double rest_moving_fraction = 0.0;     ///< theirs, worst variant
  double objective = 0.0;                ///< mean RMS / rule-PI RMS
  int evaluations = 0;                   ///< objective evaluations (each: every task)
  std::vector<TaskComparison> tasks;
};

PiRule pi_75_rule(const sim::FineMotionSetup& s, const BaseSensorTuningOptions& o = {});

/// Tunes the base-sensor gains; the PI references alongside.
BaseSensorTuningResult tune_base_sensor(const sim::FineMotionSetup& s, const BaseSensorTuningOptions& o = {});

/// The same report for given gains (nothing tuned but the searched PI).
BaseSensorTuningResult evaluate_base_sensor(const sim::FineMotionSetup& s, const model::BaseSensorTuning& g,
                                            const BaseSensorTuningOptions& o = {});

}  // namespace loopsmith::design
