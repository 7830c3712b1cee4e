// qft-drive: the drive constraint (seed 000, Eq. 2) on every plant, exact, and QFT bounds on the
// Nichols chart (man/qft-drive.1).
#include <cmath>
#include <fmt/format.h>
#include <optional>

#include "common/tool.hpp"
#include "loopsmith/analysis/drive.hpp"
#include "loopsmith/analysis/nichols.hpp"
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
  bool quiet = false;
};

}  // namespace

int main(int argc, char** argv) {
  using namespace loopsmith;
  Options o;
  const std::string tool = "qft-drive";
  return app::run_tool(
      tool, "Drive-signal bound |Gc/(1+Gc P)| theta_max <= limit on a plant set, and QFT bounds", argc, argv,
      [&](CLI::App& a) {
        a.add_option("plants", o.plant_files, "plant set TOML file(s)")->required();
        a.add_option("-c,--compensator", o.compensator_file, "compensator TOML (or a gain file)")->required();
        a.add_option("--theta-max", o.theta_max, "largest reference step, with its unit (5deg, 0.087rad)")
            ->capture_default_str();
        a.add_option("--limit", o.limit, "allowed command peak [counts]")->capture_default_str();
        a.add_option("--sample-rate", o.sample_rate_hz, "check the loop as it runs at this rate [Hz]");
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
        a.add_flag("-q,--quiet", o.quiet, "do not list failed checks on stderr");
      },
      [&]() -> int {
        analysis::DriveOptions d;
        d.theta_max_rad = io::parse_angle(o.theta_max, "--theta-max");
        if (!(d.theta_max_rad > 0.0)) throw UsageError(fmt::format("--theta-max {} must be positive", o.theta_max));
        if (!(o.limit > 0.0 && std::isfinite(o.limit)))
          throw UsageError(fmt::format("--limit {} must be a positive number of counts", o.limit));
        app::check_sample_rate(o.sample_rate_hz);
        if (!(o.w_min > 0.0 && o.w_max > o.w_min)) throw UsageError("--w-min and --w-max must satisfy 0 < min < max");
        if (o.points < 2 || o.points > 1000000) throw UsageError("--points must be between 2 and 1000000");
        for (double w : o.w_design)
          if (!(w > 0.0 && std::isfinite(w))) throw UsageError(fmt::format("--w-design {}: frequencies must be positive", w));
        const bool qft = o.mu_db || o.delta_db || o.effort || !o.qft_svg.empty();
        if (!qft && (!o.w_design.empty() || !o.nominal.empty()))
          throw UsageError("--w-design and --nominal need a QFT bound (--mu, --delta, --effort-bound or --qft-svg)");
        if (qft && o.sample_rate_hz > 0.0)
          throw UsageError("QFT bounds are for the continuous loop; drop --sample-rate or the QFT flags");
        d.limit_counts = o.limit;
        d.sample_rate_hz = o.sample_rate_hz;
        d.curves = !o.svg.empty();
        d.w_min_rad_s = o.w_min;
        d.w_max_rad_s = o.w_max;
        d.points = o.points;

        std::vector<model::Plant> plants = io::read_plant_sets(o.plant_files);
        const model::Compensator comp = io::read_compensator(o.compensator_file);
        const auto drive = analysis::analyze_drive(plants, comp.tf, d);

        std::optional<analysis::QftResult> q;
        if (qft) {
          analysis::QftOptions qo;
          if (!o.w_design.empty()) qo.w_design_rad_s = o.w_design;
          qo.mu_db = o.mu_db;
          qo.delta_db = o.delta_db;
          qo.control_effort = o.effort;
          qo.theta_max_rad = d.theta_max_rad;
          qo.limit_counts = d.limit_counts;
          if (!o.nominal.empty()) {
            std::size_t i = 0;
            while (i < plants.size() && plants[i].name != o.nominal) ++i;
            if (i == plants.size()) throw UsageError(fmt::format("--nominal {:?}: no plant of that name", o.nominal));
            qo.nominal = i;
          }
          q = analysis::analyze_qft(plants, comp.tf, qo);
        }

        std::string text = o.json ? report::drive_json(drive, q ? &*q : nullptr) : report::drive_table(drive);
        if (q && !o.json && !q->checks.empty()) text += "\n" + report::qft_table(*q);
        if (!o.svg.empty()) {
          std::string title = fmt::format("Drive signal bound: |Gc/(1+Gc P)| x {:.3g} deg", d.theta_max_rad * 57.29577951308232);
          if (o.sample_rate_hz > 0) title += fmt::format(", {:g} Hz", o.sample_rate_hz);
          io::write_file_atomically(o.svg, report::drive_svg(drive, title));
        }
        if (q && !o.qft_svg.empty()) {
          const model::Plant& p0 = plants[q->options.nominal];
          const analysis::LoopShape shape(lti::series(comp.tf, p0.tf).num(), lti::series(comp.tf, p0.tf).den(), 0.0);
          std::vector<std::pair<double, double>> curve;
          for (double w : lti::log_grid(1e-3, 1e3, 600)) {
            auto pt = shape.at(w);
            curve.emplace_back(pt.phase_deg, pt.gain_db);
          }
          io::write_file_atomically(o.qft_svg, report::qft_svg(*q, curve, "QFT bounds and templates, nominal " + p0.name));
        }
        app::emit(o.output, text);

        bool ok = drive.all_pass();
        if (!o.quiet)
          for (const auto& p : drive.plants)
            if (!p.pass)
              app::warn(tool, p.closed_loop_stable
                                  ? fmt::format("check failed: {}: drive peak {:.1f} counts > limit {:g} counts at {:.4g} rad/s",
                                                p.name, p.peak_counts, o.limit, p.w_peak_rad_s)
                                  : fmt::format("check failed: {}: closed loop is unstable", p.name));
        if (q) {
          for (const auto& c : q->checks)
            if (!c.pass && !o.quiet)
              app::warn(tool, fmt::format("check failed: {} at {:g} rad/s on {}: {:.2f} dB > {:.2f} dB",
                                          analysis::to_string(c.spec), c.w_rad_s, c.plant, c.value_db, c.bound_db));
          ok = ok && q->all_pass();
        }
        return ok ? app::kOk : app::kCheckFailed;
      });
}
