// nichols: margins of a compensator on a plant set, the Nichols chart, and checks that fail a
// script (man/nichols.1).
#include <cmath>
#include <fmt/format.h>
#include <optional>

#include "common/loop_compensator.hpp"
#include "common/confidence.hpp"
#include "common/tool.hpp"
#include "loopsmith/analysis/nichols.hpp"
#include "loopsmith/analysis/uncertainty.hpp"
#include "loopsmith/error.hpp"
#include "loopsmith/io/atomic_file.hpp"
#include "loopsmith/io/compensator_file.hpp"
#include "loopsmith/report/nichols_report.hpp"
#include "loopsmith/io/plant_set.hpp"
#include "loopsmith/model/plant.hpp"

namespace {

struct Options {
  std::vector<std::string> plant_files;
  std::string compensator_file;
  std::string joint;
  double sample_rate_hz = 0.0;
  bool json = false;
  std::string output;
  std::string csv;
  std::string svg;
  double w_min = 0.01;
  double w_max = 1000.0;
  int points = 500;
  std::optional<double> require_gm, require_pm, require_ms;
  loopsmith::app::ConfidenceFlags confidence;
  bool quiet = false;
};

}  // namespace

int main(int argc, char** argv) {
  using namespace loopsmith;
  Options o;
  const std::string tool = "nichols";
  CLI::App* ap = nullptr;
  return app::run_tool(
      tool, "Stability margins and Nichols chart of a compensator on a plant set", argc, argv,
      [&](CLI::App& a) {
        ap = &a;
        a.add_option("plants", o.plant_files, "plant set TOML file(s)")->required();
        a.add_option("-c,--compensator", o.compensator_file,
                     "compensator TOML, or a gain file (its sections are checked, at its rate); without it, the plants alone");
        a.add_option("--joint", o.joint, "with a gain file as -c: the joint whose sections are checked (default: the only one)");
        a.add_option("--sample-rate", o.sample_rate_hz,
                     "analyze the loop as it runs at this rate [Hz]: compensator by Tustin, plant under ZOH")->check(app::positive_rate());
        a.add_flag("--json", o.json, "print one JSON document instead of the table");
        a.add_option("-o,--output", o.output, "write the table or JSON here instead of stdout");
        a.add_option("--csv", o.csv, "write the Nichols curves (plant, w_rad_s, gain_db, phase_deg) to FILE");
        a.add_option("--svg", o.svg, "write the Nichols chart to FILE");
        a.add_option("--w-min", o.w_min, "curve grid start [rad/s]")->capture_default_str();
        a.add_option("--w-max", o.w_max, "curve grid end [rad/s]")->capture_default_str();
        a.add_option("--points", o.points, "curve grid points (log spaced)")->capture_default_str();
        a.add_option("--require-gm", o.require_gm, "exit 1 unless every gain margin is at least DB");
        a.add_option("--require-pm", o.require_pm, "exit 1 unless every phase margin is at least DEG");
        a.add_option("--require-ms", o.require_ms, "exit 1 unless every peak sensitivity is at most DB");
        app::add_confidence_flags(a, o.confidence, "each figure");
        a.add_flag("-q,--quiet", o.quiet, "do not list failed checks on stderr");
      },
      [&]() -> int {
        if (!(o.w_min > 0.0 && std::isfinite(o.w_min)))
          throw UsageError(fmt::format("--w-min {} must be positive", o.w_min));
        if (!(o.w_max > o.w_min && std::isfinite(o.w_max)))
          throw UsageError(fmt::format("--w-max {} must exceed --w-min {}", o.w_max, o.w_min));
        if (o.points < 2 || o.points > 1000000)
          throw UsageError(fmt::format("--points {} must be between 2 and 1000000", o.points));

        std::vector<model::Plant> plants = io::read_plant_sets(o.plant_files);
        std::optional<io::LoopCompensator> comp;
        if (!o.compensator_file.empty()) comp = app::read_loop_compensator(o.compensator_file, o.joint, &o.sample_rate_hz);
        else if (!o.joint.empty()) throw UsageError("--joint needs a gain file as -c");

        analysis::NicholsOptions opt;
        opt.sample_rate_hz = o.sample_rate_hz;
        if (comp) opt.discrete = comp->discrete;
        if (comp) opt.loop_delay_s = comp->loop_delay_s(o.sample_rate_hz);
        opt.curves = !o.csv.empty() || !o.svg.empty();
        opt.w_min_rad_s = o.w_min;
        opt.w_max_rad_s = o.w_max;
        opt.points = o.points;
        if (comp) opt.compensator_name = comp->name;
        const auto result = analysis::analyze_nichols(plants, comp ? &comp->continuous.tf : nullptr, opt);
        std::optional<analysis::UncertaintyResult> intervals;
        if (const auto uo_opt = app::uncertainty_options(*ap, o.confidence)) {
          const analysis::UncertaintyOptions& uo = *uo_opt;
          intervals = analysis::analyze_uncertainty(plants, comp ? &comp->continuous.tf : nullptr, opt, uo);
          for (const auto& l : intervals->loops)
            for (const auto* f : {&l.gm_db, &l.pm_deg, &l.dm_s, &l.ms_db})
              if (f->compared && !f->agree && !o.quiet) {
                app::warn(tool, l.name + ": first-order and Monte Carlo intervals disagree (see the table); checks take the lower bound");
                break;
              }
        }
        const analysis::UncertaintyResult* iv = intervals ? &*intervals : nullptr;
        const auto groups = model::condition_groups(plants);
        const std::string text = o.json ? report::margins_json(result, iv, groups) : report::margins_table(result, iv, groups);
        if (!o.svg.empty()) {
          std::string title = comp ? "Nichols chart: Gc P" : "Nichols chart: P";
          if (o.sample_rate_hz > 0) title += fmt::format(", sampled at {:g} Hz", o.sample_rate_hz);
          io::write_file_atomically(o.svg, report::nichols_svg(result, title));
        }
        if (!o.csv.empty()) io::write_file_atomically(o.csv, report::nichols_csv(result));
        app::emit(o.output, text);

        analysis::Requirements req{o.require_gm, o.require_pm, o.require_ms};
        const auto fails = intervals ? analysis::check_requirements(*intervals, result, req) : analysis::check_requirements(result, req);
        if (!o.quiet)
          for (const auto& f : fails) app::warn(tool, "check failed: " + f);
        return fails.empty() ? app::kOk : app::kCheckFailed;
      },
      {{"UncertaintyOptions::confidence", "--confidence"}, {"UncertaintyOptions::samples", "--samples"}});
}
