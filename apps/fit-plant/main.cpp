// fit-plant: plant models from sweep logs or frequency responses, one [[plant]] per input
// (man/fit-plant.1).
#include <cmath>
#include <filesystem>
#include <fmt/format.h>

#include "common/tool.hpp"
#include "loopsmith/error.hpp"
#include "loopsmith/ident/fit.hpp"
#include "loopsmith/ident/frf.hpp"
#include "loopsmith/io/atomic_file.hpp"
#include "loopsmith/report/ident_report.hpp"
#include "loopsmith/io/log_csv.hpp"
#include "loopsmith/io/log_mat.hpp"
#include "loopsmith/io/plant_set.hpp"
#include "loopsmith/io/frf_csv.hpp"
#include "loopsmith/model/plant.hpp"

namespace {

using namespace loopsmith;

struct Options {
  std::vector<std::string> inputs;
  std::vector<std::string> names;
  ident::PlantFitJob job;
  bool json = false, table = false, together = false;
  std::string reference;
  std::string output, svg;
};

}  // namespace

int main(int argc, char** argv) {
  Options o;
  const std::string tool = "fit-plant";
  return app::run_tool(
      tool, "Fit plant models K/(a s^3 + b s^2 + s) (or other orders) to sweep logs or frequency responses", argc, argv,
      [&](CLI::App& a) {
        a.add_option("inputs", o.inputs, "sweep log CSV(s) or frequency response CSV(s) (sweep analyze)")->required();
        a.add_option("--name", o.names, "plant names, one per input (default: the file stems)");
        a.add_option("--time-col", o.job.columns.time, "time column [s]")->capture_default_str();
        a.add_option("--input-col", o.job.columns.input, "command column [counts]")->capture_default_str();
        a.add_option("--output-col", o.job.columns.output, "position column [rad]")->capture_default_str();
        a.add_option("--reference-col", o.job.columns.reference, "reference column [rad]; present means closed loop")
            ->capture_default_str();
        a.add_option("--zeros", o.job.fit.structure.zeros, "numerator degree")->capture_default_str();
        a.add_option("--poles", o.job.fit.structure.poles, "poles besides the integrators")->capture_default_str();
        a.add_option("--integrators", o.job.fit.structure.integrators, "poles at s = 0")->capture_default_str();
        a.add_option("--method", o.job.method, "log analysis: auto, stepped or welch")->capture_default_str();
        a.add_flag("--frequency-domain", o.job.frequency_only, "from a log, stop after the frequency-domain fit");
        a.add_flag("--deadzone", o.job.fit.deadzone, "time domain: also estimate an input deadzone");
        a.add_flag("--friction", o.job.fit.friction,
                   "time domain: also estimate stick-slip friction (Coulomb deflection, stiction ratio) into [plant.friction]");
        a.add_flag("--hydraulic", o.job.fit.hydraulic,
                   "time domain: fit a hydraulic joint (square-root valve, oil, leakage, torque friction) and write its "
                   "linearization");
        a.add_option("--bootstrap", o.job.friction_bootstrap,
                     "with --friction: the standard deviations from N refits of logs simulated from the fit (8 to 1000; "
                     "0: from the curvature)")
            ->capture_default_str();
        a.add_option("--bootstrap-seed", o.job.bootstrap_seed, "with --bootstrap: the first refit's noise seed")
            ->capture_default_str();
        a.add_flag("--together", o.together,
                   "with --friction or --hydraulic: the input logs are of one joint (several levels): one plant");
        a.add_flag("--continuous", o.job.continuous, "fit the continuous model, ignoring the sampling (biased for rig data)");
        a.add_option("--sample-rate", o.job.sample_rate_hz, "rate of a frequency response's data [Hz] (default: its file's)")->check(app::positive_rate());
        a.add_option("--dac-limit", o.job.dac_limit_counts, "warn when |u| reaches this [counts]")->capture_default_str();
        a.add_option("--max-iterations", o.job.fit.max_iterations, "Levenberg-Marquardt iterations a stage")->capture_default_str();
        a.add_flag("--json", o.json, "print one JSON document instead of the plant set");
        a.add_flag("--table", o.table, "print a table instead of the plant set");
        a.add_option("--reference", o.reference, "with --table: plant set to print beside the fits, in order");
        a.add_option("-o,--output", o.output, "write the plant set (or JSON, table) here instead of stdout");
        a.add_option("--svg", o.svg, "write the data-vs-model Bode chart to FILE");
        auto& fc = o.job.frf_columns;
        a.add_option("--frf-frequency-col", fc.frequency, "an analyser's response: its frequency column");
        a.add_option("--frf-frequency-unit", fc.frequency_unit, "... in Hz or rad/s (required with the column)");
        a.add_option("--frf-magnitude-col", fc.magnitude, "... its magnitude column");
        a.add_option("--frf-magnitude-unit", fc.magnitude_unit, "... in dB or linear (required with the column)");
        a.add_option("--frf-phase-col", fc.phase, "... its phase column");
        a.add_option("--frf-phase-unit", fc.phase_unit, "... in deg or rad (required with the column)");
        a.add_option("--frf-coherence-col", fc.coherence, "... its coherence column (optional; weights the fit)");
      },
      [&]() -> int {
        if (o.together && !o.job.fit.friction && !o.job.fit.hydraulic)
          throw UsageError("--together goes with --friction or --hydraulic");
        if (o.together && o.names.size() > 1) throw UsageError("--together fits one plant: give one --name or none");
        if (!o.together && !o.names.empty() && o.names.size() != o.inputs.size())
          throw UsageError(fmt::format("{} --name for {} inputs: give one a input or none", o.names.size(), o.inputs.size()));
        if (o.json && o.table) throw UsageError("--json and --table: choose one");
        if (!o.reference.empty() && !o.table) throw UsageError("--reference goes with --table");
        o.job.validate();
        std::vector<model::Plant> reference;
        if (!o.reference.empty()) reference = io::read_plant_set(o.reference).plants;
        std::vector<model::FittedPlant> fits;
        int code = app::kOk;
        // A MAT-file is a log of named variables; a CSV may also be a frequency response, whose
        // comment lines (the rate) are read from its text.
        const auto read = [&](const std::string& path, std::string& text) {
          const bool mat = io::is_mat_file(path);
          text = mat ? std::string() : io::read_file(path, io::kMaxCsvBytes);
          return mat ? io::read_log_mat(path) : io::parse_log_csv(text, path);
        };
        if (o.together) {
          std::vector<model::LogTable> tables;
          for (const auto& path : o.inputs) {
            std::string text;
            tables.push_back(read(path, text));
            if (io::is_frf_table(tables.back(), o.job.columns.input))
              throw UsageError(fmt::format("{}: --{} fits logs, not frequency responses", path,
                                           o.job.fit.friction ? "friction" : "hydraulic"));
          }
          std::vector<const model::LogTable*> all;
          for (const auto& t : tables) all.push_back(&t);
          fits.push_back(ident::fit_plant_logs(
              all, o.names.empty() ? std::filesystem::path(o.inputs[0]).stem().string() : o.names[0], o.job));
        } else {
          for (std::size_t i = 0; i < o.inputs.size(); ++i) {
            const std::string& path = o.inputs[i];
            std::string text;
            const auto table = read(path, text);
            fits.push_back(ident::fit_plant(table, text, o.names.empty() ? std::filesystem::path(path).stem().string() : o.names[i],
                                            o.job));
          }
        }
        // What each fit's data say of it (its source: the input, or the logs fitted together).
        // With --friction the model is not linear: what friction distorts, it fits.
        const char* nonlinear = o.job.fit.friction    ? "; --friction fits stick-slip friction to it"
                                : o.job.fit.hydraulic ? "; --hydraulic fits the valve and torque friction to it"
                                                      : nullptr;
        for (const auto& p : fits) {
          const std::string& path = p.source;
          if (p.clipped_fraction > 0.0)
            app::warn(tool, fmt::format("{}: the command is at the DAC limit (|u| >= {:g} counts) for {:.2f} % of the log; "
                                        "the model is linear",
                                        path, o.job.dac_limit_counts, 100.0 * p.clipped_fraction));
          if (const std::string m = report::motionless_summary(p.frf); !m.empty()) app::warn(tool, path + ": " + m);
          if (const std::string m = report::unsupported_mode_summary(p); !m.empty()) app::warn(tool, path + ": " + m);
          if (const std::string d = report::distortion_summary(p.frf); !d.empty())
            app::warn(tool, fmt::format("{}: {}{}", path, d, nonlinear ? nonlinear : "; the linear model cannot be trusted there"));
          if (const auto lv = ident::level_diagnosis(p.frf)) {
            const std::string summary = report::level_diagnosis_summary(*lv);
            if (!summary.empty())
              app::warn(tool, fmt::format("{}: the response changes with the command level ({:.4g} to {:.4g}): {}{}", path,
                                          lv->low_level, lv->high_level, summary,
                                          nonlinear ? nonlinear
                                                    : "; the model is linear, fitted to all levels (sweep analyze --diagnose "
                                                      "shows the change)"));
          }
          if (const std::string b = report::bootstrap_summary(p.fit); !b.empty()) app::warn(tool, path + ": " + b);
          if (!p.fit.friction_note.empty())
            app::warn(tool, path + ": " + p.fit.friction_note + (p.fit.hydraulic ? "" : "; no [plant.friction]"));
          if (!p.fit.converged) {
            app::warn(tool, fmt::format("{}: {} fit failed: {}; best parameters: {}", path, p.fit.domain, p.fit.message,
                                        report::describe_fit(p.fit)));
            code = app::kNumerical;
          }
        }
        if (code != app::kOk) return code;  // nothing written
        if (!o.svg.empty()) io::write_file_atomically(o.svg, report::fit_bode_svg(fits));
        const std::string text = o.json    ? report::fitted_plants_json(fits)
                                 : o.table ? report::fitted_plants_table(fits, o.reference.empty() ? nullptr : &reference)
                                           : io::format_fitted_plant_set(fits);
        app::emit(o.output, text);
        return app::kOk;
      },
      app::FieldFlags{{"LogColumns::time", "--time-col"},
                      {"LogColumns::input", "--input-col"},
                      {"LogColumns::output", "--output-col"},
                      {"LogColumns::reference", "--reference-col"},
                      {"ModelStructure::zeros", "--zeros"},
                      {"ModelStructure::poles", "--poles"},
                      {"ModelStructure::integrators", "--integrators"},
                      {"PlantFitJob::method", "--method"},
                      {"PlantFitJob::sample_rate_hz", "--sample-rate"},
                      {"PlantFitJob::dac_limit_counts", "--dac-limit"},
                      {"PlantFitJob::continuous", "--continuous"},
                      {"PlantFitJob::frequency_only", "--frequency-domain"},
                      {"FitOptions::deadzone", "--deadzone"},
                      {"FitOptions::friction", "--friction"},
                      {"FitOptions::hydraulic", "--hydraulic"},
                      {"FitOptions::max_iterations", "--max-iterations"},
                      {"PlantFitJob::friction_bootstrap", "--bootstrap"},
                      {"PlantFitJob::bootstrap_seed", "--bootstrap-seed"},
                      {"FrfColumns::frequency_unit", "--frf-frequency-unit"},
                      {"FrfColumns::magnitude_unit", "--frf-magnitude-unit"},
                      {"FrfColumns::phase_unit", "--frf-phase-unit"},
                      {"FrfColumns::frequency", "--frf-frequency-col"},
                      {"FrfColumns::magnitude", "--frf-magnitude-col"},
                      {"FrfColumns::phase", "--frf-phase-col"},
                      {"FrfColumns::coherence", "--frf-coherence-col"}});
}
