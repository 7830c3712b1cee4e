// df-limitcycle: friction limit cycles by describing functions (seed 000, Fig. 8), their
// stability, and the true cycle they approximate (man/df-limitcycle.1).
#include <cmath>
#include <fmt/format.h>
#include <numbers>
#include <optional>

#include "common/tool.hpp"
#include "loopsmith/analysis/cycle_simulation.hpp"
#include "loopsmith/analysis/limit_cycle.hpp"
#include "loopsmith/analysis/nichols.hpp"
#include "loopsmith/model/nonlinearity.hpp"
#include "loopsmith/error.hpp"
#include "loopsmith/io/atomic_file.hpp"
#include "loopsmith/io/compensator_file.hpp"
#include "loopsmith/report/limit_cycle_report.hpp"
#include "loopsmith/io/plant_set.hpp"
#include "loopsmith/io/units.hpp"
#include "loopsmith/lti/discretize.hpp"
#include "loopsmith/io/nonlinearity_spec.hpp"
#include "loopsmith/model/plant.hpp"

namespace {
struct Options {
  std::vector<std::string> plant_files;
  std::string compensator_file;
  std::string deflection = "0.001";
  std::vector<double> ratios{1.0, 1.1, 1.25, 1.5, 2.0, 3.0, 5.0, 10.0};
  std::string nonlinearity;
  double sample_rate_hz = 0.0;
  bool exact = false, simulate = false, json = false, quiet = false;
  std::string output, svg;
  std::optional<double> require_max_amplitude;
};
}  // namespace

int main(int argc, char** argv) {
  using namespace loopsmith;
  Options o;
  const std::string tool = "df-limitcycle";
  CLI::App* ap = nullptr;
  return app::run_tool(
      tool, "Friction limit cycles of a compensated joint by describing functions, and the true cycle", argc, argv,
      [&](CLI::App& a) {
        ap = &a;
        a.add_option("plants", o.plant_files, "plant set TOML file(s)")->required();
        a.add_option("-c,--compensator", o.compensator_file, "compensator TOML (or a gain file)")->required();
        a.add_option("--coulomb-deflection", o.deflection, "Coulomb deflection d = F_c/k [rad] (or with a unit: 1mrad)")
            ->capture_default_str();
        a.add_option("--ratios", o.ratios, "stiction/Coulomb ratios, comma separated (>= 1)")->delimiter(',');
        a.add_option("--nonlinearity", o.nonlinearity,
                     "another element instead: relay:M, hysteresis:M,h, deadzone:D, saturation:A, backlash:B, "
                     "stick-slip:D,R, table:x:y,...");
        a.add_option("--sample-rate", o.sample_rate_hz, "analyze the loop as it runs at this rate [Hz]");
        a.add_flag("--exact", o.exact, "also solve for the true periodic orbit (shooting; needs --sample-rate)");
        a.add_flag("--simulate", o.simulate, "also run the loop in time from each cycle and measure it (needs --sample-rate)");
        a.add_flag("--json", o.json, "print one JSON document instead of the table");
        a.add_option("-o,--output", o.output, "write the table or JSON here instead of stdout");
        a.add_option("--svg", o.svg, "write the Nichols chart with the -1/N curves (Fig. 8, 9) to FILE");
        a.add_option("--require-max-amplitude", o.require_max_amplitude,
                     "exit 1 when a stable cycle's amplitude at the element input exceeds RAD");
        a.add_flag("-q,--quiet", o.quiet, "do not list failed checks on stderr");
      },
      [&]() -> int {
        double d = 0.0;
        try {
          std::size_t used = 0;
          d = std::stod(o.deflection, &used);
          if (used != o.deflection.size()) d = io::parse_angle(o.deflection, "--coulomb-deflection");
        } catch (const std::invalid_argument&) {
          d = io::parse_angle(o.deflection, "--coulomb-deflection");
        }
        if (!(d > 0.0 && std::isfinite(d)))
          throw UsageError(fmt::format("--coulomb-deflection {} must be a positive angle", o.deflection));
        for (double r : o.ratios)
          if (!(r >= 1.0 && std::isfinite(r)))
            throw UsageError(fmt::format("--ratios: {} is below 1 (stiction is at least the Coulomb friction)", r));
        app::check_sample_rate(o.sample_rate_hz);
        if ((o.exact || o.simulate) && o.sample_rate_hz <= 0.0)
          throw UsageError("--exact and --simulate run the loop as it runs: give --sample-rate");
        if (!o.nonlinearity.empty() && (ap->count("--ratios") || ap->count("--coulomb-deflection")))
          throw UsageError("--nonlinearity replaces the stick-slip family: drop --ratios and --coulomb-deflection");
        if (o.require_max_amplitude && !(*o.require_max_amplitude > 0.0))
          throw UsageError("--require-max-amplitude must be positive");
        std::vector<std::unique_ptr<model::Nonlinearity>> elements;
        std::vector<double> ratio_of;
        if (!o.nonlinearity.empty()) {
          elements.push_back(io::parse_nonlinearity(o.nonlinearity, "--nonlinearity"));
          ratio_of.push_back(0.0);
        } else {
          for (double r : o.ratios) {
            elements.push_back(model::make_stick_slip(d, r));
            ratio_of.push_back(r);
          }
        }
        std::vector<model::Plant> plants = io::read_plant_sets(o.plant_files);
        const model::Compensator comp = io::read_compensator(o.compensator_file);
        const double T = o.sample_rate_hz > 0.0 ? 1.0 / o.sample_rate_hz : 0.0;

        std::vector<analysis::LimitCycleCase> cases;
        std::vector<analysis::NicholsCurve> loops, critical;
        for (const auto& p : plants) {
          const auto L = analysis::make_loop(comp.tf, p.tf, T);
          const analysis::LoopShape shape(L.num, L.den, T);
          for (std::size_t i = 0; i < elements.size(); ++i) {
            analysis::LimitCycleCase c;
            c.plant = p.name;
            c.ratio = ratio_of[i];
            c.element = elements[i]->name();
            c.result = analysis::find_limit_cycles(*elements[i], L, {});
            analysis::CycleSimOptions so;
            so.sample_rate_hz = o.sample_rate_hz;
            for (auto& y : c.result.cycles) {
              if (o.simulate) y.simulated = analysis::simulate_cycle(comp, p.tf, *elements[i], y, so);
              if (o.exact) {
                y.exact = analysis::exact_cycle(comp, p.tf, *elements[i], y, so);
                if (y.exact->found && !y.exact->stable)
                  y.exact->note = "unstable on its pattern of sample-quantized slip events; a loop near it keeps "
                                  "oscillating about it, moving between neighbouring patterns";
              }
              const auto pt = shape.at(y.w_rad_s);
              c.markers.emplace_back(pt.phase_deg, pt.gain_db);
            }
            cases.push_back(std::move(c));
          }
          if (!o.svg.empty()) {
            analysis::NicholsCurve nc{p.name, {}, {}};
            for (double w : lti::log_grid(1e-3, T > 0 ? 0.999 * std::numbers::pi / T : 1e3, 800)) {
              const auto pt = shape.at(w);
              nc.phase_deg.push_back(pt.phase_deg);
              nc.gain_db.push_back(pt.gain_db);
            }
            loops.push_back(std::move(nc));
          }
        }
        if (!o.svg.empty()) {
          for (std::size_t i = 0; i < elements.size(); ++i) {
            analysis::NicholsCurve cc{ratio_of[i] > 0 ? fmt::format("r={:g}", ratio_of[i]) : elements[i]->name(), {}, {}};
            const double a0 = elements[i]->threshold() > 0 ? elements[i]->threshold() * 1.0001 : 1e-6;
            double last = NAN;
            for (int k = 0; k < 300; ++k) {
              const double A = a0 * std::pow(1e3, k / 299.0);
              const auto n = model::describing_function(*elements[i], A);
              if (std::abs(n) == 0.0) continue;
              const auto c = -1.0 / n;
              double ph = std::arg(c) * 180.0 / std::numbers::pi;
              if (ph > 0) ph -= 360.0;
              if (std::isfinite(last)) ph -= 360.0 * std::round((ph - last) / 360.0);
              last = ph;
              cc.phase_deg.push_back(ph);
              cc.gain_db.push_back(20.0 * std::log10(std::abs(c)));
            }
            critical.push_back(std::move(cc));
          }
          io::write_file_atomically(o.svg, report::limit_cycle_svg(loops, critical, cases,
                                                                "Friction limit cycles: loops and -1/N(A), d = " +
                                                                    fmt::format("{:g} mrad", d * 1e3)));
        }
        const std::string text =
            o.json ? report::limit_cycle_json(cases, o.sample_rate_hz) : report::limit_cycle_table(cases, o.exact, o.simulate);
        app::emit(o.output, text);
        int fails = 0;
        if (o.require_max_amplitude)
          for (const auto& c : cases)
            for (const auto& y : c.result.cycles)
              if (y.stable && y.amplitude_rad > *o.require_max_amplitude) {
                ++fails;
                if (!o.quiet)
                  app::warn(tool, fmt::format("check failed: {}{}: stable cycle of {:.4g} rad > {:g} rad", c.plant,
                                              c.ratio > 0 ? fmt::format(", ratio {:g}", c.ratio) : "", y.amplitude_rad,
                                              *o.require_max_amplitude));
              }
        return fails ? app::kCheckFailed : app::kOk;
      });
}
