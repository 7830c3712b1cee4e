// qft-drive: the drive constraint ([HDTS] Eq. 2) on every plant, exact, and QFT bounds on the
// Nichols chart (man/qft-drive.1).
#include <cmath>
#include <fmt/format.h>
#include <optional>

#include "common/loop_compensator.hpp"
#include "common/confidence.hpp"
#include "common/tool.hpp"
#include "loopsmith/analysis/drive.hpp"
#include "loopsmith/analysis/uncertainty.hpp"
#include "loopsmith/analysis/qft.hpp"
#include "loopsmith/error.hpp"
#include "loopsmith/io/atomic_file.hpp"
#include "loopsmith/io/compensator_file.hpp"
#include "loopsmith/report/drive_report.hpp"
#include "loopsmith/io/plant_set.hpp"
#include "loopsmith/io/units.hpp"
#include "loopsmith/model/plant.hpp"

namespace {

struct Options {
  std::vector<std::string> plant_files;
  std::string compensator_file;
  std::string joint;
  std::string theta_max = "5deg";
  double limit = 1000.0;
  double sample_rate_hz = 0.0;
  bool json = false;
  std::string output, svg, qft_svg;
  double w_min = 0.01, w_max = 1000.0;
  int points = 400;
  std::vector<double> w_design;
  std::optional<double> mu_db, delta_db;
  bool effort = false;
  std::string nominal;
  loopsmith::app::ConfidenceFlags confidence;
  bool quiet = false;
};

}  // namespace

int main(int argc, char** argv) {
  using namespace loopsmith;
  Options o;
  const std::string tool = "qft-drive";
  CLI::App* ap = nullptr;
  return app::run_tool(
      tool, "Drive-signal bound |Gc/(1+Gc P)| theta_max <= limit on a plant set, and QFT bounds", argc, argv,
      [&](CLI::App& a) {
        ap = &a;
        a.add_option("plants", o.plant_files, "plant set TOML file(s)")->required();
        a.add_option("-c,--compensator", o.compensator_file,
                     "compensator TOML, or a gain file (its sections are checked, at its rate)")->required();
        a.add_option("--joint", o.joint, "with a gain file as -c: the joint whose sections are checked (default: the only one)");
        a.add_option("--theta-max", o.theta_max, "largest reference step, with its unit (5deg, 0.087rad)")
            ->capture_default_str();
        a.add_option("--limit", o.limit, "allowed command peak [counts]")->capture_default_str();
        a.add_option("--sample-rate", o.sample_rate_hz, "check the loop as it runs at this rate [Hz]")->check(app::positive_rate());
        a.add_flag("--json", o.json, "print one JSON document instead of the table");
        a.add_option("-o,--output", o.output, "write the table or JSON here instead of stdout");
        a.add_option("--svg", o.svg, "write the drive chart (Fig. 10) to FILE");
        a.add_option("--qft-svg", o.qft_svg, "write the QFT chart (templates, bounds, nominal loop) to FILE");
        a.add_option("--w-min", o.w_min, "chart grid start [rad/s]")->capture_default_str();
        a.add_option("--w-max", o.w_max, "chart grid end [rad/s]")->capture_default_str();
        a.add_option("--points", o.points, "chart grid points")->capture_default_str();
        a.add_option("--w-design", o.w_design, "QFT design frequencies [rad/s], comma separated")->delimiter(',');
        a.add_option("--mu", o.mu_db, "QFT robust-stability bound |L/(1+L)| <= MU [dB] at the design frequencies");
        a.add_option("--delta", o.delta_db, "QFT sensitivity bound |1/(1+L)| <= DELTA [dB] at the design frequencies");
        a.add_flag("--effort-bound", o.effort, "also draw and check the control-effort bound at the design frequencies");
        a.add_option("--nominal", o.nominal, "name of the QFT nominal plant (default: the first)");
        app::add_confidence_flags(a, o.confidence, "each drive peak");
        a.add_flag("-q,--quiet", o.quiet, "do not list failed checks on stderr");
      },
      [&]() -> int {
        const io::LoopCompensator comp = app::read_loop_compensator(o.compensator_file, o.joint, &o.sample_rate_hz);
        analysis::DriveOptions d;
        d.discrete = comp.discrete;
        d.theta_max_rad = io::parse_angle(o.theta_max, "--theta-max");
        d.limit_counts = o.limit;
        d.sample_rate_hz = o.sample_rate_hz;
        d.curves = !o.svg.empty();
        d.w_min_rad_s = o.w_min;
        d.w_max_rad_s = o.w_max;
        d.points = o.points;
        d.loop_delay_s = comp.loop_delay_s(o.sample_rate_hz);
        d.counts_per_unit = comp.counts_per_unit;
        d.validate();
        const bool qft = o.mu_db || o.delta_db || o.effort || !o.qft_svg.empty();
        if (!qft && (!o.w_design.empty() || !o.nominal.empty()))
          throw UsageError("--w-design and --nominal need a QFT bound (--mu, --delta, --effort-bound or --qft-svg)");
        if (qft && o.sample_rate_hz > 0.0)
          throw UsageError(comp.discrete ? "QFT bounds are for the continuous loop, and a gain file's joint runs sampled: give "
                                           "its continuous design as a compensator file, or drop the QFT flags"
                                         : "QFT bounds are for the continuous loop; drop --sample-rate or the QFT flags");

        std::vector<model::Plant> plants = io::read_plant_sets(o.plant_files);
        const auto uo_opt = app::uncertainty_options(*ap, o.confidence);
        std::optional<analysis::QftResult> q;
        if (qft) {
          analysis::QftOptions qo;
          if (!o.w_design.empty()) qo.w_design_rad_s = o.w_design;
          qo.mu_db = o.mu_db;
          qo.delta_db = o.delta_db;
          qo.control_effort = o.effort;
          qo.theta_max_rad = d.theta_max_rad;
          qo.limit_counts = d.limit_counts;
          qo.nominal_curve = !o.qft_svg.empty();
          qo.loop_delay_s = comp.loop_delay_s(0.0);
          if (!o.nominal.empty()) {
            const model::Plant* p0 = model::find_plant(plants, o.nominal);
            if (!p0) throw UsageError(fmt::format("--nominal {:?}: no plant of that name", o.nominal));
            qo.nominal = static_cast<std::size_t>(p0 - plants.data());
          }
          qo.validate(plants.size());
          // With --confidence, the templates hold each uncertain plant's region of that probability.
          std::optional<analysis::QftCloud> cloud;
          if (uo_opt) cloud = analysis::qft_cloud(plants, qo, *uo_opt);
          q = analysis::analyze_qft(plants, comp.continuous.tf, qo, cloud ? &*cloud : nullptr);
        }
        const auto drive = analysis::analyze_drive(plants, comp.continuous.tf, d);
        std::optional<analysis::DriveUncertaintyResult> intervals;
        if (uo_opt) {
          const analysis::UncertaintyOptions& uo = *uo_opt;
          intervals = analysis::analyze_drive_uncertainty(plants, comp.continuous.tf, d, uo);
          for (const auto& p : intervals->plants)
            if (p.peak_counts.compared && !p.peak_counts.agree && !o.quiet)
              app::warn(tool, p.name + ": first-order and Monte Carlo intervals of the drive peak disagree (see the table)");
        }
        const analysis::DriveUncertaintyResult* iv = intervals ? &*intervals : nullptr;
        const auto groups = model::condition_groups(plants);
        std::string text = o.json ? report::drive_json(drive, q ? &*q : nullptr, iv, groups) : report::drive_table(drive, iv, groups);
        if (q && !o.json && !q->checks.empty()) text += "\n" + report::qft_table(*q);
        if (!o.svg.empty()) io::write_file_atomically(o.svg, report::drive_svg(drive, report::drive_chart_title(drive)));
        if (q && !o.qft_svg.empty())
          io::write_file_atomically(o.qft_svg, report::qft_svg(*q, q->nominal_curve, "QFT bounds and templates, nominal " + q->nominal));
        app::emit(o.output, text);

        auto fails = intervals ? analysis::check_drive(*intervals, drive) : analysis::check_drive(drive);
        if (q)
          for (auto& f : analysis::check_qft(*q)) fails.push_back(std::move(f));
        if (!o.quiet)
          for (const auto& f : fails) app::warn(tool, "check failed: " + f);
        return fails.empty() ? app::kOk : app::kCheckFailed;
      },
      {{"DriveOptions::theta_max_rad", "--theta-max"},
       {"UncertaintyOptions::confidence", "--confidence"},
       {"UncertaintyOptions::samples", "--samples"},
       {"DriveOptions::limit_counts", "--limit"},
       {"DriveOptions::sample_rate_hz", "--sample-rate"},
       {"DriveOptions::w_min_rad_s", "--w-min"},
       {"DriveOptions::w_max_rad_s", "--w-max"},
       {"DriveOptions::points", "--points"},
       {"QftOptions::w_design_rad_s", "--w-design"},
       {"QftOptions::mu_db", "--mu"},
       {"QftOptions::delta_db", "--delta"}});
}
