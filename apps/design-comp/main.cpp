// design-comp: synthesize a compensator of the paper's structure for a plant set, or take one
// (--from), check it as it will run, and emit the gain file (man/design-comp.1).
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>

#include "common/tool.hpp"
#include "loopsmith/model/discrete_compensator.hpp"
#include "loopsmith/design/synthesis.hpp"
#include "loopsmith/error.hpp"
#include "loopsmith/io/atomic_file.hpp"
#include "loopsmith/io/compensator_file.hpp"
#include "loopsmith/io/gain_file.hpp"
#include "loopsmith/io/plant_set.hpp"
#include "loopsmith/io/units.hpp"
#include "loopsmith/model/gains.hpp"
#include "loopsmith/model/plant.hpp"

namespace {

using namespace loopsmith;

struct Options {
  std::string plant_file;
  std::string from, baseline, output;
  double sample_rate_hz = 0.0;
  bool json = false;
  double stiffness = 10000.0, gm = 20.0, pm = 60.0, limit = 1000.0;
  std::string theta_max = "5deg";
  std::string objective = "crossover";
  std::string deflection = "1mrad";
  double stiction_ratio = 10.0;
  int zeros = 1, poles = 2;
  bool no_integral = false;
  unsigned seed = 1;
  int evaluations = 6000;
  std::string discretization = "fit";
  std::string prewarp;
  double output_limit = 2047.0, integral_limit = 1000.0, sign_change_factor = 0.0;
  std::string joint = "joint";
  bool update = false, force = false, quiet = false;
};

std::string list(const std::vector<double>& v) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += fmt::format("{}{:.6g}", i ? ", " : "", v[i]);
  return s.empty() ? "-" : s;
}

std::string fig(double v, const char* spec) {
  if (std::isnan(v)) return "-";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return fmt::format(fmt::runtime(spec), v);
}

nlohmann::ordered_json jnum(double v) { return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr); }

nlohmann::ordered_json design_json(const model::Compensator& c, const design::Evaluation& e) {
  nlohmann::ordered_json j;
  j["name"] = c.name;
  j["gain"] = c.gain;
  j["zeros_rad_s"] = c.zeros_rad_s;
  j["poles_rad_s"] = c.poles_rad_s;
  j["ki"] = c.ki;
  j["feasible"] = e.feasible;
  j["binding"] = e.binding;
  j["objective_value"] = jnum(e.objective);
  j["worst_gain_margin_db"] = jnum(e.worst_gm_db);
  j["worst_phase_margin_deg"] = jnum(e.worst_pm_deg);
  j["worst_ms_db"] = jnum(e.worst_ms_db);
  j["min_w_gain_crossover_rad_s"] = jnum(e.min_crossover_rad_s);
  j["max_drive_peak_counts"] = jnum(e.max_drive_counts);
  j["max_limit_cycle_rad"] = jnum(e.max_limit_cycle_rad);
  nlohmann::ordered_json ps = nlohmann::ordered_json::array();
  for (const auto& p : e.plants)
    ps.push_back({{"name", p.name},
                  {"gain_margin_db", jnum(p.gain_margin_db)},
                  {"phase_margin_deg", jnum(p.phase_margin_deg)},
                  {"ms_db", jnum(p.ms_db)},
                  {"w_gain_crossover_rad_s", jnum(p.w_gain_crossover_rad_s)},
                  {"drive_peak_counts", jnum(p.drive_peak_counts)},
                  {"closed_loop_stable", p.closed_loop_stable}});
  j["plants"] = ps;
  return j;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  const std::string tool = "design-comp";
  CLI::App* app_ptr = nullptr;
  return app::run_tool(
      tool, "Synthesize (or take) a compensator for a plant set, check it as it runs, emit the gain file", argc, argv,
      [&](CLI::App& a) {
        app_ptr = &a;
        a.add_option("plants", o.plant_file, "plant set TOML")->required();
        a.add_option("--from", o.from, "skip synthesis: check, discretize and emit this compensator");
        a.add_option("--baseline", o.baseline, "a design to show beside (and start the search from), e.g. Eq. 1");
        a.add_option("--sample-rate", o.sample_rate_hz, "the loop's rate [Hz]; the design is judged as it runs there");
        a.add_option("-o,--output", o.output, "write the gain file here (needs --sample-rate)");
        a.add_flag("--json", o.json, "print the report as one JSON document");
        a.add_option("--stiffness", o.stiffness, "DC gain at least this [counts/rad]")->capture_default_str();
        a.add_option("--gm", o.gm, "gain margin at least this on every plant [dB]")->capture_default_str();
        a.add_option("--pm", o.pm, "phase margin at least this on every plant [deg]")->capture_default_str();
        a.add_option("--theta-max", o.theta_max, "drive bound's reference step, with its unit")->capture_default_str();
        a.add_option("--limit", o.limit, "drive bound [counts]")->capture_default_str();
        a.add_option("--objective", o.objective,
                     "crossover (widest worst-case), ms (smallest worst-case) or limit-cycle (smallest friction cycle)")
            ->capture_default_str();
        a.add_option("--coulomb-deflection", o.deflection, "limit-cycle objective: the friction's Coulomb deflection")
            ->capture_default_str();
        a.add_option("--stiction-ratio", o.stiction_ratio, "limit-cycle objective: stiction / Coulomb (>= 1)")
            ->capture_default_str();
        a.add_option("--zeros", o.zeros, "lead zeros")->capture_default_str();
        a.add_option("--poles", o.poles, "lag poles")->capture_default_str();
        a.add_flag("--no-integral", o.no_integral, "no parallel ki/s path");
        a.add_option("--seed", o.seed, "seed of the global search")->capture_default_str();
        a.add_option("--evaluations", o.evaluations, "evaluations of the global search")->capture_default_str();
        a.add_option("--discretization", o.discretization, "fit (the default: within 0.1 dB and 1 deg to Nyquist/5), tustin, matched or zoh")->capture_default_str();
        a.add_option("--prewarp", o.prewarp, "Tustin prewarping frequency [rad/s], or auto");
        a.add_option("--output-limit", o.output_limit, "runtime command saturation [counts]")->capture_default_str();
        a.add_option("--integral-limit", o.integral_limit, "clamp on the integral term [counts]")->capture_default_str();
        a.add_option("--sign-change-factor", o.sign_change_factor,
                     "the integral is multiplied by this when the error changes sign")
            ->capture_default_str();
        a.add_option("--joint", o.joint, "joint name in the gain file")->capture_default_str();
        a.add_flag("--update", o.update, "add the joint to the existing -o gain file (replacing one of the same name)");
        a.add_flag("--force", o.force, "write the gain file even if the design fails a check (still exit 1)");
        a.add_flag("-q,--quiet", o.quiet, "no progress line, no failure list on stderr");
      },
      [&]() -> int {
        CLI::App& a = *app_ptr;
        design::DesignSpecs specs;
        specs.stiffness_counts_per_rad = o.stiffness;
        specs.gm_min_db = o.gm;
        specs.pm_min_deg = o.pm;
        specs.theta_max_rad = io::parse_angle(o.theta_max, "--theta-max");
        specs.drive_limit_counts = o.limit;
        specs.sample_rate_hz = o.sample_rate_hz;
        specs.coulomb_deflection_rad = io::parse_angle(o.deflection, "--coulomb-deflection");
        specs.stiction_ratio = o.stiction_ratio;
        if (!(specs.coulomb_deflection_rad > 0.0) || !(o.stiction_ratio >= 1.0))
          throw UsageError("--coulomb-deflection must be positive and --stiction-ratio at least 1");
        app::check_sample_rate(o.sample_rate_hz);
        if (!o.output.empty() && o.sample_rate_hz <= 0.0)
          throw UsageError("-o writes a gain file for the loop as it runs: give --sample-rate");
        if (o.update && o.output.empty()) throw UsageError("--update needs -o");
        if (!(o.stiffness > 0.0) || !(o.limit > 0.0) || !(specs.theta_max_rad > 0.0))
          throw UsageError("--stiffness, --limit and --theta-max must be positive");
        if (!(o.output_limit > 0.0) || !(o.integral_limit >= 0.0) || !(o.sign_change_factor >= 0.0 && o.sign_change_factor <= 1.0))
          throw UsageError("--output-limit must be positive, --integral-limit not negative, --sign-change-factor in [0, 1]");
        if (!o.from.empty())
          for (const char* f : {"--zeros", "--poles", "--no-integral", "--seed", "--evaluations"})
            if (a.count(f) > 0) throw UsageError(fmt::format("--from takes a design as it is; {} is for synthesis", f));
        const auto objective = design::objective_from_string(o.objective);
        model::DiscretizeOptions dopt;
        dopt.method = model::discretization_from_string(o.discretization);
        if (!o.prewarp.empty()) {
          if (dopt.method != model::Discretization::kTustin) throw UsageError("--prewarp is for --discretization tustin");
          if (o.prewarp == "auto") {
            dopt.auto_prewarp = true;
          } else {
            try {
              dopt.prewarp_rad_s = std::stod(o.prewarp);
            } catch (...) {
              throw UsageError(fmt::format("--prewarp {}: a frequency in rad/s, or auto", o.prewarp));
            }
            if (!(dopt.prewarp_rad_s > 0.0) || (o.sample_rate_hz > 0 && dopt.prewarp_rad_s >= std::numbers::pi * o.sample_rate_hz))
              throw UsageError(fmt::format("--prewarp {} must be between 0 and the Nyquist frequency", o.prewarp));
          }
        }

        const model::PlantSet set = io::read_plant_set(o.plant_file);
        std::optional<model::Compensator> baseline;
        if (!o.baseline.empty()) {
          baseline = io::read_compensator(o.baseline);
          if (baseline->name.empty()) baseline->name = std::filesystem::path(o.baseline).stem().string();
        }

        // The design: given, or synthesized.
        model::Compensator chosen;
        design::Evaluation chosen_eval;
        bool synthesized = false;
        int evaluations = 0;
        if (!o.from.empty()) {
          chosen = io::read_compensator(o.from);
          if (chosen.name.empty()) chosen.name = std::filesystem::path(o.from).stem().string();
          chosen_eval = design::evaluate(chosen, set.plants, specs, objective);
        } else {
          design::SynthesisOptions so;
          so.zeros = o.zeros;
          so.poles = o.poles;
          so.integral = !o.no_integral;
          so.objective = objective;
          so.seed = o.seed;
          so.global_evaluations = o.evaluations;
          if (o.evaluations < 100) throw UsageError("--evaluations must be at least 100");
          const bool tty = ::isatty(2) && !o.quiet;
          if (tty)
            so.progress = [&](int n, double best, bool feasible) {
              std::fprintf(stderr, "\r%s: %d evaluations, %s", tool.c_str(), n,
                           feasible ? fmt::format("best objective {:.4g}   ", best).c_str() : "no feasible design yet   ");
            };
          const auto r = design::synthesize(set.plants, specs, so, baseline ? &*baseline : nullptr);
          if (tty) std::fprintf(stderr, "\r%-60s\r", "");
          chosen = r.design;
          chosen_eval = r.evaluation;
          synthesized = true;
          evaluations = r.evaluations;
        }
        std::optional<design::Evaluation> base_eval;
        if (baseline) base_eval = design::evaluate(*baseline, set.plants, specs, objective);

        // What the loop will run, and its figures.
        std::optional<model::DiscreteCompensator> disc;
        std::optional<design::Evaluation> run_eval;
        model::DiscretizationError derr;
        if (o.sample_rate_hz > 0.0) {
          const double T = 1.0 / o.sample_rate_hz;
          disc = model::discretize(chosen, T, dopt);
          const double dc = chosen.form == model::Compensator::Form::kPaper ? chosen.gain : chosen.tf.static_gain();
          run_eval = design::evaluate(*disc, dc, set.plants, specs, objective);
          derr = model::discretization_error(chosen, *disc, 1e-3, 0.2 * std::numbers::pi / T);
        }
        const design::Evaluation& final_eval = run_eval ? *run_eval : chosen_eval;
        const bool pass = final_eval.feasible;

        // The report.
        std::string out;
        if (o.json) {
          nlohmann::ordered_json j;
          j["plant_set"] = o.plant_file;
          j["sample_rate_hz"] = o.sample_rate_hz > 0 ? nlohmann::ordered_json(o.sample_rate_hz) : nlohmann::ordered_json(nullptr);
          j["specs"] = {{"stiffness_counts_per_rad", specs.stiffness_counts_per_rad},
                        {"gm_min_db", specs.gm_min_db},
                        {"pm_min_deg", specs.pm_min_deg},
                        {"theta_max_rad", specs.theta_max_rad},
                        {"drive_limit_counts", specs.drive_limit_counts}};
          j["objective"] = synthesized ? design::to_string(objective) : "given";
          j["evaluations"] = evaluations;
          if (baseline) j["baseline"] = design_json(*baseline, *base_eval);
          j["design"] = design_json(chosen, final_eval);
          if (disc) {
            j["discrete"] = {{"method", model::to_string(disc->method)},
                             {"prewarp_rad_s", disc->prewarp_rad_s},
                             {"sections", disc->sections.size()},
                             {"max_gain_error_db", derr.max_gain_db},
                             {"max_phase_error_deg", derr.max_phase_deg},
                             {"up_to_rad_s", derr.w_max_rad_s}};
          }
          j["pass"] = pass;
          j["gain_file"] = (!o.output.empty() && (pass || o.force)) ? nlohmann::ordered_json(o.output) : nlohmann::ordered_json(nullptr);
          out = j.dump(2) + "\n";
        } else {
          out += fmt::format("design-comp: {} plants from {}; {}\n", set.plants.size(), o.plant_file,
                             o.sample_rate_hz > 0 ? fmt::format("loop sampled at {:g} Hz", o.sample_rate_hz)
                                                  : std::string("continuous loop"));
          out += fmt::format("specs: DC gain >= {:g} counts/rad, GM >= {:g} dB, PM >= {:g} deg, drive <= {:g} counts at {:.4g} deg\n",
                             specs.stiffness_counts_per_rad, specs.gm_min_db, specs.pm_min_deg, specs.drive_limit_counts,
                             specs.theta_max_rad * 180.0 / std::numbers::pi);
          const char* what = objective == design::Objective::kCrossover        ? "widest worst-case gain crossover"
                             : objective == design::Objective::kPeakSensitivity ? "smallest worst-case peak sensitivity"
                                                                                : "smallest predicted friction limit cycle";
          if (objective == design::Objective::kLimitCycle)
            out += fmt::format("friction: stick-slip, d = {:g} mrad, stiction ratio {:g}\n", specs.coulomb_deflection_rad * 1e3,
                               specs.stiction_ratio);
          out += synthesized ? fmt::format("objective: {} ({} evaluations, seed {})\n\n", what, evaluations, o.seed)
                             : std::string("design given (--from)\n\n");
          std::vector<std::pair<std::string, std::pair<const model::Compensator*, const design::Evaluation*>>> cols;
          if (baseline) cols.push_back({baseline->name + " (baseline)", {&*baseline, &*base_eval}});
          cols.push_back({synthesized ? std::string("synthesized") : chosen.name, {&chosen, &chosen_eval}});
          auto row = [&](const std::string& label, auto f) {
            std::string r = fmt::format("{:<26}", label);
            for (const auto& c : cols) r += fmt::format("  {:<24}", f(*c.second.first, *c.second.second));
            out += r + "\n";
          };
          std::string head = fmt::format("{:<26}", "");
          for (const auto& c : cols) head += fmt::format("  {:<24}", c.first);
          out += head + "\n";
          auto pn = [](const design::Evaluation& e, std::size_t i) { return i < e.plants.size() ? e.plants[i].name : ""; };
          row("gain [counts/rad]", [](const model::Compensator& c, const design::Evaluation&) { return fmt::format("{:.6g}", c.gain); });
          row("zeros [rad/s]", [](const model::Compensator& c, const design::Evaluation&) { return list(c.zeros_rad_s); });
          row("poles [rad/s]", [](const model::Compensator& c, const design::Evaluation&) { return list(c.poles_rad_s); });
          row("ki [counts/(rad s)]", [](const model::Compensator& c, const design::Evaluation&) { return fmt::format("{:.6g}", c.ki); });
          row("worst GM [dB]", [&](const model::Compensator&, const design::Evaluation& e) {
            return fig(e.worst_gm_db, "{:.3f}") + " (" + pn(e, e.worst_gm_plant) + ")"; });
          row("worst PM [deg]", [&](const model::Compensator&, const design::Evaluation& e) {
            return fig(e.worst_pm_deg, "{:.3f}") + " (" + pn(e, e.worst_pm_plant) + ")"; });
          row("worst Ms [dB]", [&](const model::Compensator&, const design::Evaluation& e) {
            return fig(e.worst_ms_db, "{:.3f}") + " (" + pn(e, e.worst_ms_plant) + ")"; });
          row("min crossover [rad/s]", [&](const model::Compensator&, const design::Evaluation& e) {
            return fig(e.min_crossover_rad_s, "{:.5g}") + " (" + pn(e, e.min_crossover_plant) + ")"; });
          row("max drive [counts]", [&](const model::Compensator&, const design::Evaluation& e) {
            return fig(e.max_drive_counts, "{:.1f}") + " (" + pn(e, e.max_drive_plant) + ")"; });
          if (objective == design::Objective::kLimitCycle)
            row("largest cycle [mrad]", [&](const model::Compensator&, const design::Evaluation& e) {
              return e.max_limit_cycle_rad > 0 ? fmt::format("{:.4f} ({})", e.max_limit_cycle_rad * 1e3, pn(e, e.max_limit_cycle_plant))
                                               : std::string("none");
            });
          row("meets specs", [](const model::Compensator&, const design::Evaluation& e) { return std::string(e.feasible ? "yes" : "NO"); });
          if (!chosen_eval.feasible) out += fmt::format("\nbinding: {}\n", chosen_eval.binding);
          if (disc) {
            out += fmt::format("\nas it runs: {}{} at {:g} Hz, {} section(s){}; discretization error to {:.4g} rad/s: {:.3f} dB, {:.3f} deg\n",
                               model::to_string(disc->method),
                               disc->prewarp_rad_s > 0 ? fmt::format(" prewarped at {:.4g} rad/s", disc->prewarp_rad_s) : "",
                               o.sample_rate_hz, disc->sections.size(), disc->ki != 0.0 ? " + integral" : "",
                               derr.w_max_rad_s, derr.max_gain_db, derr.max_phase_deg);
            out += fmt::format("{:<12}  {:>8}  {:>8}  {:>7}  {:>10}  {:>12}  {}\n", "plant", "GM_dB", "PM_deg", "Ms_dB",
                               "w_gc_rad/s", "drive_counts", "stable");
            for (const auto& p : run_eval->plants)
              out += fmt::format("{:<12}  {:>8}  {:>8}  {:>7}  {:>10}  {:>12}  {}\n", p.name, fig(p.gain_margin_db, "{:.3f}"),
                                 fig(p.phase_margin_deg, "{:.3f}"), fig(p.ms_db, "{:.3f}"),
                                 fig(p.w_gain_crossover_rad_s, "{:.5g}"), fig(p.drive_peak_counts, "{:.1f}"),
                                 p.closed_loop_stable ? "yes" : "NO");
          }
          if (!o.output.empty())
            out += (pass || o.force) ? fmt::format("\ngain file: {} (joint \"{}\"){}\n", o.output, o.joint,
                                                   pass ? "" : " -- written with --force although a check fails")
                                     : std::string("\nno gain file written: the design fails a check (--force writes it anyway)\n");
        }

        // The gain file, only for a design that passes (or --force).
        if (!o.output.empty() && (pass || o.force)) {
          model::GainFile g;
          if (o.update && std::filesystem::exists(o.output)) g = io::read_gain_file(o.output);
          model::GainFileJoint j;
          j.name = o.joint;
          j.sample_rate_hz = o.sample_rate_hz;
          j.compensator = chosen;
          j.discrete = *disc;
          j.output_limit_counts = o.output_limit;
          j.integral_limit_counts = o.integral_limit;
          j.integral_sign_change_factor = o.sign_change_factor;
          j.design.plant_set = o.plant_file;
          j.design.objective = synthesized ? design::to_string(objective) : "given";
          j.design.stiffness_counts_per_rad = specs.stiffness_counts_per_rad;
          j.design.gm_min_db = specs.gm_min_db;
          j.design.pm_min_deg = specs.pm_min_deg;
          j.design.theta_max_rad = specs.theta_max_rad;
          j.design.drive_limit_counts = specs.drive_limit_counts;
          j.design.discretization_max_gain_db = derr.max_gain_db;
          j.design.discretization_max_phase_deg = derr.max_phase_deg;
          for (const auto& p : run_eval->plants)
            j.design.plants.push_back({p.name, p.gain_margin_db, p.phase_margin_deg, p.ms_db, p.w_gain_crossover_rad_s,
                                       p.drive_peak_counts, p.closed_loop_stable});
          bool replaced = false;
          for (auto& existing : g.joints)
            if (existing.name == j.name) {
              existing = j;
              replaced = true;
            }
          if (!replaced) g.joints.push_back(j);
          io::write_file_atomically(o.output, io::format_gain_file(g));
        }
        app::emit("", out);

        if (!pass && !o.quiet) app::warn(tool, "check failed: " + final_eval.binding);
        if (pass) return app::kOk;
        // Synthesis that cannot meet the specs is a numerical outcome (3); a given design that
        // fails is a failed check (1).
        return synthesized ? app::kNumerical : app::kCheckFailed;
      });
}
