// tune-basesensor: P + base-sensor control ([MFBS] Eqs. 8-9) tuned on the simulated Titan II's
// fine-motion tasks against PI by the paper's 75 % rule and a searched PI (man/tune-basesensor.1).
#include <cmath>
#include <fmt/format.h>
#include <iostream>
#include <optional>
#include <unistd.h>

#include "common/titan_setup.hpp"
#include "common/tool.hpp"
#include "loopsmith/design/basesensor_tuning.hpp"
#include "loopsmith/error.hpp"
#include "loopsmith/io/atomic_file.hpp"
#include "loopsmith/io/basesensor_gains.hpp"
#include "loopsmith/report/basesensor_report.hpp"
#include "loopsmith/io/plant_set.hpp"
#include "loopsmith/sim/hydraulic_joint.hpp"
#include "loopsmith/model/plant.hpp"

namespace {
struct Options {
  std::string plant_file, plant_name, evaluate, gains_out = "basesensor-gains.toml", output;
  std::vector<std::string> tasks;
  double stiction = 0.15, coulomb = 0.10;
  std::uint64_t seed = 1;
  int evaluations = 150, grid = 7, pi_evaluations = 80, pi_grid = 10;
  bool json = false, quiet = false, no_gains = false;
  std::optional<double> require_improvement;
};

}  // namespace

int main(int argc, char** argv) {
  using namespace loopsmith;
  Options o;
  const std::string tool = "tune-basesensor";
  return app::run_tool(
      tool, "Tune P + base-sensor control ([MFBS]) on the simulated Titan II against PI", argc, argv,
      [&](CLI::App& a) {
        a.add_option("--plant", o.plant_file, "build the joints from this plant set (fit-plant's output), first plant");
        a.add_option("--plant-name", o.plant_name, "the plant of --plant to use, by name");
        a.add_option("--stiction", o.stiction, "stiction, a fraction of each joint's torque capacity")->capture_default_str();
        a.add_option("--coulomb", o.coulomb, "Coulomb friction, a fraction of capacity")->capture_default_str();
        a.add_option("--tasks", o.tasks, "tasks, comma separated: triangle-1.5,triangle-0.5,sine,sine-payload,circle")
            ->delimiter(',');
        a.add_option("--evaluate", o.evaluate, "evaluate this base-sensor gain file instead of tuning");
        a.add_option("-g,--gains", o.gains_out, "write the tuned gains here")->capture_default_str();
        a.add_flag("--no-gains", o.no_gains, "do not write a gain file");
        a.add_option("--evaluations", o.evaluations, "Subplex evaluations for the base-sensor gains")->capture_default_str();
        a.add_option("--grid", o.grid, "points a side of the screened start grid (P, I, g)")->capture_default_str();
        a.add_option("--pi-evaluations", o.pi_evaluations, "Subplex evaluations for the searched PI")->capture_default_str();
        a.add_option("--pi-grid", o.pi_grid, "points a side of the searched PI's start grid")->capture_default_str();
        a.add_option("--seed", o.seed, "seed of the base sensor's noise")->capture_default_str();
        a.add_flag("--json", o.json, "print one JSON document instead of the table");
        a.add_option("-o,--output", o.output, "write the table or JSON here instead of stdout");
        a.add_option("--require-improvement", o.require_improvement,
                     "exit 1 unless every task's improvement over the 75 %-rule PI is at least FRACTION");
        a.add_flag("-q,--quiet", o.quiet, "no progress lines on stderr");
      },
      [&]() -> int {
        if (!(o.coulomb > 0.0 && o.coulomb < 1.0 && std::isfinite(o.coulomb)))
          throw UsageError(fmt::format("--coulomb {} must be a fraction in (0, 1) of the torque capacity", o.coulomb));
        if (!(o.stiction >= o.coulomb && o.stiction < 1.0))
          throw UsageError(fmt::format("--stiction {} must be at least --coulomb ({}) and below 1", o.stiction, o.coulomb));
        for (auto [flag, v] : {std::pair{"--evaluations", o.evaluations}, std::pair{"--pi-evaluations", o.pi_evaluations}})
          if (v < 1 || v > 100000) throw UsageError(fmt::format("{} {} must be in 1..100000", flag, v));
        for (auto [flag, v] : {std::pair{"--grid", o.grid}, std::pair{"--pi-grid", o.pi_grid}})
          if (v < 1 || v > 50) throw UsageError(fmt::format("{} {} must be in 1..50", flag, v));
        if (!o.plant_name.empty() && o.plant_file.empty()) throw UsageError("--plant-name needs --plant");
        if (o.require_improvement && !(*o.require_improvement <= 1.0 && std::isfinite(*o.require_improvement)))
          throw UsageError("--require-improvement must be a fraction at most 1");

        sim::FineMotionSetup setup;
        setup.arm.seed = o.seed;
        setup.arm.stiction_fraction = o.stiction;
        setup.arm.coulomb_fraction = o.coulomb;
        if (!o.plant_file.empty()) app::set_titan_plant(setup, o.plant_file, o.plant_name);
        design::BaseSensorTuningOptions opt;
        opt.local_evaluations = o.evaluations;
        opt.grid_points = o.grid;
        opt.pi_search_evaluations = o.pi_evaluations;
        opt.pi_grid_points = o.pi_grid;
        if (!o.tasks.empty()) {
          opt.tasks.clear();
          for (const auto& id : o.tasks) opt.tasks.push_back(sim::task_by_id(id));
        }
        if (!o.quiet && isatty(STDERR_FILENO))
          opt.progress = [&tool](const std::string& line) { app::warn(tool, line); };

        std::optional<model::BaseSensorGainFile> given;
        if (!o.evaluate.empty()) {
          given = io::read_basesensor_gains(o.evaluate);
          if (std::abs(given->sample_time_s - setup.arm.control_period_s) > 1e-12)
            throw InputError(o.evaluate, 0,
                             fmt::format("sample_time_s = {} is not the simulated arm's period, {} s",
                                         given->sample_time_s, setup.arm.control_period_s));
        }
        const auto r = given ? design::evaluate_base_sensor(setup, given->tuning, opt)
                             : design::tune_base_sensor(setup, opt);
        if (!r.pi_rule.found) {
          app::warn(tool, "the PI never oscillated at rest up to 1e8: no 75 % rule reference");
          return app::kNumerical;
        }
        model::BaseSensorGainFile out;
        out.sample_time_s = setup.arm.control_period_s;
        out.tuning = r.gains;
        out.joints = sim::joint_gains(setup, r.gains);
        if (!given && !r.rest_ok) {
          app::warn(tool, "no gains in the bounds keep the joint from oscillating at rest; nothing written");
          return app::kNumerical;
        }
        app::emit(o.output, o.json ? report::format_basesensor_json(r, out.joints) : report::format_basesensor_table(r));
        if (!given && !o.no_gains) io::write_file_atomically(o.gains_out, io::format_basesensor_gains(out));
        int status = app::kOk;
        if (given && !r.rest_ok) {
          if (!o.quiet) app::warn(tool, "check failed: the joint oscillates at rest with these gains");
          status = app::kCheckFailed;
        }
        if (o.require_improvement)
          for (const auto& t : r.tasks)
            if (t.improvement < *o.require_improvement) {
              if (!o.quiet)
                app::warn(tool, fmt::format("check failed: {}: improvement {:.3f} below {}", t.name, t.improvement,
                                            *o.require_improvement));
              status = app::kCheckFailed;
            }
        return status;
      });
}
