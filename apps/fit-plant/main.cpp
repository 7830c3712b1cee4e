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
#include "loopsmith/io/plant_set.hpp"
#include "loopsmith/io/frf_csv.hpp"
#include "loopsmith/model/plant.hpp"

namespace {

using namespace loopsmith;

struct Options {
  std::vector<std::string> inputs;
  std::vector<std::string> names;
  model::LogColumns columns;
  ident::ModelStructure structure;
  std::string method = "auto";
  bool frequency_only = false;
  bool deadzone = false;
  bool continuous = false;
  double sample_rate_hz = 0.0;
  double dac_limit = 2047.0;
  int max_iterations = 200;
  bool json = false, table = false;
  std::string reference;
  std::string output, svg;
};

std::string describe(const model::PlantFit& f) {
  std::string s = fmt::format("num = [{:.8g}]", fmt::join(f.tf.num().descending(), ", "));
  s += fmt::format(", den = [{:.8g}]", fmt::join(f.tf.den().descending(), ", "));
  if (f.domain == "time") s += fmt::format(", bias = {:.6g} counts, y0 = {:.6g} rad", f.bias_counts, f.y0_rad);
  return s;
}

model::FittedPlant fit_one(const Options& o, const std::string& path, const std::string& name) {
  const std::string text = io::read_file(path);
  const auto table = io::parse_log_csv(text, path);
  model::FittedPlant p;
  p.name = name;
  p.source = path;
  ident::FitOptions fo;
  fo.structure = o.structure;
  fo.deadzone = o.deadzone;
  fo.max_iterations = o.max_iterations;
  if (io::is_frf_table(table, o.columns.input)) {
    if (o.deadzone) throw UsageError(fmt::format("{}: --deadzone needs a log, not a frequency response", path));
    p.frf = io::parse_frf_csv(table, text);
    p.sample_rate_hz = o.continuous ? 0.0 : o.sample_rate_hz > 0 ? o.sample_rate_hz : p.frf.sample_rate_hz;
    fo.sample_rate_hz = p.sample_rate_hz;
    p.fit = ident::fit_frequency_response(p.frf, fo);
    return p;
  }
  const auto s = io::load_signals(table, o.columns, o.dac_limit);
  p.clipped_fraction = s.clipped_fraction;
  if (s.clipped_fraction > 0.0)
    app::warn("fit-plant", fmt::format("{}: the command is at the DAC limit (|u| >= {:g} counts) for {:.2f} % of the log; "
                                       "the model is linear",
                                       path, o.dac_limit, 100.0 * s.clipped_fraction));
  std::string method = o.method;
  if (method == "auto") method = ident::looks_stepped(s) ? "stepped" : "welch";
  if (method == "stepped")
    p.frf = ident::analyze_stepped_sine(s);
  else if (method == "welch")
    p.frf = ident::analyze_welch(s);
  else
    throw UsageError(fmt::format("--method {}: use auto, stepped or welch", o.method));
  p.sample_rate_hz = o.continuous ? 0.0 : 1.0 / s.sample_time_s;
  fo.sample_rate_hz = p.sample_rate_hz;
  p.fit = ident::fit_frequency_response(p.frf, fo);
  if (!o.frequency_only && p.fit.converged) {
    if (o.continuous) throw UsageError("--continuous fits a frequency response only: add --frequency-domain");
    p.fit = ident::fit_time_domain(s, p.fit, fo);
    ident::score(p.fit, p.frf, p.sample_rate_hz);
  }
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  const std::string tool = "fit-plant";
  return app::run_tool(
      tool, "Fit plant models K/(a s^3 + b s^2 + s) (or other orders) to sweep logs or frequency responses", argc, argv,
      [&](CLI::App& a) {
        a.add_option("inputs", o.inputs, "sweep log CSV(s) or frequency response CSV(s) (sweep analyze)")->required();
        a.add_option("--name", o.names, "plant names, one per input (default: the file stems)");
        a.add_option("--time-col", o.columns.time, "time column [s]")->capture_default_str();
        a.add_option("--input-col", o.columns.input, "command column [counts]")->capture_default_str();
        a.add_option("--output-col", o.columns.output, "position column [rad]")->capture_default_str();
        a.add_option("--reference-col", o.columns.reference, "reference column [rad]; present means closed loop")
            ->capture_default_str();
        a.add_option("--zeros", o.structure.zeros, "numerator degree")->capture_default_str();
        a.add_option("--poles", o.structure.poles, "poles besides the integrators")->capture_default_str();
        a.add_option("--integrators", o.structure.integrators, "poles at s = 0")->capture_default_str();
        a.add_option("--method", o.method, "log analysis: auto, stepped or welch")->capture_default_str();
        a.add_flag("--frequency-domain", o.frequency_only, "from a log, stop after the frequency-domain fit");
        a.add_flag("--deadzone", o.deadzone, "time domain: also estimate an input deadzone");
        a.add_flag("--continuous", o.continuous, "fit the continuous model, ignoring the sampling (biased for rig data)");
        a.add_option("--sample-rate", o.sample_rate_hz, "rate of a frequency response's data [Hz] (default: its file's)");
        a.add_option("--dac-limit", o.dac_limit, "warn when |u| reaches this [counts]")->capture_default_str();
        a.add_option("--max-iterations", o.max_iterations, "Levenberg-Marquardt iterations a stage")->capture_default_str();
        a.add_flag("--json", o.json, "print one JSON document instead of the plant set");
        a.add_flag("--table", o.table, "print a table instead of the plant set");
        a.add_option("--reference", o.reference, "with --table: plant set to print beside the fits, in order");
        a.add_option("-o,--output", o.output, "write the plant set (or JSON, table) here instead of stdout");
        a.add_option("--svg", o.svg, "write the data-vs-model Bode chart to FILE");
      },
      [&]() -> int {
        app::check_sample_rate(o.sample_rate_hz);
        if (!o.names.empty() && o.names.size() != o.inputs.size())
          throw UsageError(fmt::format("{} --name for {} inputs: give one a input or none", o.names.size(), o.inputs.size()));
        if (o.max_iterations < 1 || o.max_iterations > 100000)
          throw UsageError(fmt::format("--max-iterations {} must be in 1..100000", o.max_iterations));
        if (o.json && o.table) throw UsageError("--json and --table: choose one");
        if (!o.reference.empty() && !o.table) throw UsageError("--reference goes with --table");
        std::vector<model::Plant> reference;
        if (!o.reference.empty()) reference = io::read_plant_set(o.reference).plants;
        std::vector<model::FittedPlant> fits;
        int code = app::kOk;
        for (std::size_t i = 0; i < o.inputs.size(); ++i) {
          const std::string name = o.names.empty() ? std::filesystem::path(o.inputs[i]).stem().string() : o.names[i];
          fits.push_back(fit_one(o, o.inputs[i], name));
          const auto& f = fits.back().fit;
          if (!f.converged) {
            app::warn(tool, fmt::format("{}: {} fit failed: {}; best parameters: {}", o.inputs[i], f.domain, f.message,
                                        describe(f)));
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
      app::FieldFlags{{"LogColumns::time", "--time-col"}, {"LogColumns::input", "--input-col"}, {"LogColumns::output", "--output-col"}, {"LogColumns::reference", "--reference-col"}});
}
