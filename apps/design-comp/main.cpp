// design-comp: synthesize a compensator of the paper's structure for a plant set, or take one
// (--from), check it as it will run, and emit the gain file (man/design-comp.1).
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fmt/format.h>
#include <optional>

#include "common/confidence.hpp"
#include "common/tool.hpp"
#include "loopsmith/runtime/hardware.hpp"
#include "loopsmith/model/discrete_compensator.hpp"
#include "loopsmith/design/compensator_design.hpp"
#include "loopsmith/report/design_report.hpp"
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
  int compute_delay_samples = 0;
  bool no_integral = false;
  design::SynthesisOptions synthesis;  // structure, seed, evaluations and the search box, as the flags set them
  std::string discretization = "fit";
  std::string prewarp;
  double output_limit = runtime::kDacMaxCounts, integral_limit = 1000.0, sign_change_factor = 0.0;
  std::string joint = "joint";
  bool update = false, force = false, quiet = false;
  app::ConfidenceFlags confidence{std::nullopt, 10000, 1, "--confidence-seed"};
};

// The library's fields, as this tool's flags (in messages and in the report's notes).
const app::FieldFlags kFieldFlags = {{"DesignSpecs::stiffness_counts_per_rad", "--stiffness"},
       {"DesignSpecs::gm_min_db", "--gm"},
       {"DesignSpecs::pm_min_deg", "--pm"},
       {"DesignSpecs::theta_max_rad", "--theta-max"},
       {"DesignSpecs::drive_limit_counts", "--limit"},
       {"DesignSpecs::sample_rate_hz", "--sample-rate"},
       {"DesignSpecs::compute_delay_samples", "--compute-delay-samples"},
       {"DesignSpecs::coulomb_deflection_rad", "--coulomb-deflection"},
       {"DesignSpecs::stiction_ratio", "--stiction-ratio"},
       {"CompensatorDesignOptions::objective", "--objective"},
       {"SynthesisOptions::zeros", "--zeros"},
       {"SynthesisOptions::poles", "--poles"},
       {"SynthesisOptions::global_evaluations", "--evaluations"},
       {"SynthesisOptions::corner_min_rad_s", "--corner-min"},
       {"SynthesisOptions::corner_max_rad_s", "--corner-max"},
       {"SynthesisOptions::gain_max_factor", "--gain-max-factor"},
       {"SynthesisOptions::ki_min", "--ki-min"},
       {"SynthesisOptions::ki_max", "--ki-max"},
       {"DiscretizeOptions::prewarp_rad_s", "--prewarp"},
       {"RuntimeSettings::output_limit_counts", "--output-limit"},
       {"RuntimeSettings::integral_limit_counts", "--integral-limit"},
       {"RuntimeSettings::integral_sign_change_factor", "--sign-change-factor"},
       {"UncertaintyOptions::confidence", "--confidence"},
       {"UncertaintyOptions::samples", "--samples"}};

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
        a.add_option("--sample-rate", o.sample_rate_hz, "the loop's rate [Hz]; the design is judged as it runs there")->check(app::positive_rate());
        a.add_option("--compute-delay-samples", o.compute_delay_samples,
                     "the command computed from sample k is applied at k + this (0 or 1); judged so, and written to the gain file")
            ->capture_default_str();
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
        a.add_option("--zeros", o.synthesis.zeros, "lead zeros")->capture_default_str();
        a.add_option("--poles", o.synthesis.poles, "lag poles")->capture_default_str();
        a.add_flag("--no-integral", o.no_integral, "no parallel ki/s path");
        a.add_option("--seed", o.synthesis.seed, "seed of the global search")->capture_default_str();
        a.add_option("--evaluations", o.synthesis.global_evaluations, "evaluations of the global search")->capture_default_str();
        app::add_quantity(a, "--corner-min", o.synthesis.corner_min_rad_s, io::Quantity::kAngularFrequency,
                          "synthesis: lowest corner (zero or pole) searched, with its unit");
        app::add_quantity(a, "--corner-max", o.synthesis.corner_max_rad_s, io::Quantity::kAngularFrequency,
                          "synthesis: highest corner searched, with its unit");
        a.add_option("--gain-max-factor", o.synthesis.gain_max_factor, "synthesis: gain at most this times --stiffness")
            ->capture_default_str();
        a.add_option("--ki-min", o.synthesis.ki_min, "synthesis: smallest ki searched [counts/(rad s)]")->capture_default_str();
        a.add_option("--ki-max", o.synthesis.ki_max, "synthesis: largest ki searched [counts/(rad s)]")->capture_default_str();
        a.add_option("--discretization", o.discretization, "fit (the default: within 0.1 dB and 1 deg to Nyquist/5), tustin, matched or zoh")->capture_default_str();
        a.add_option("--prewarp", o.prewarp, "Tustin prewarping frequency with its unit (15rad/s, 2.4Hz), or auto");
        a.add_option("--output-limit", o.output_limit, "runtime command saturation [counts]")->capture_default_str();
        a.add_option("--integral-limit", o.integral_limit, "clamp on the integral term [counts]")->capture_default_str();
        a.add_option("--sign-change-factor", o.sign_change_factor,
                     "the integral is multiplied by this when the error changes sign")
            ->capture_default_str();
        a.add_option("--joint", o.joint, "joint name in the gain file")->capture_default_str();
        a.add_flag("--update", o.update, "add the joint to the existing -o gain file (replacing one of the same name)");
        a.add_flag("--force", o.force, "write the gain file even if the design fails a check (still exit 1)");
        a.add_flag("-q,--quiet", o.quiet, "no progress line, no failure list on stderr");
        app::add_confidence_flags(a, o.confidence, "design on each uncertain plant's region of that probability, and give each figure");
      },
      [&]() -> int {
        CLI::App& a = *app_ptr;
        design::CompensatorDesignOptions opt;
        auto& specs = opt.specs;
        specs.stiffness_counts_per_rad = o.stiffness;
        specs.gm_min_db = o.gm;
        specs.pm_min_deg = o.pm;
        specs.theta_max_rad = io::parse_angle(o.theta_max, "--theta-max");
        specs.drive_limit_counts = o.limit;
        specs.sample_rate_hz = o.sample_rate_hz;
        specs.coulomb_deflection_rad = io::parse_angle(o.deflection, "--coulomb-deflection");
        specs.stiction_ratio = o.stiction_ratio;
        specs.compute_delay_samples = o.compute_delay_samples;
        if (!o.output.empty() && o.sample_rate_hz <= 0.0)
          throw UsageError("-o writes a gain file for the loop as it runs: give --sample-rate");
        if (o.update && o.output.empty()) throw UsageError("--update needs -o");
        if (!o.from.empty())
          for (const char* f : {"--zeros", "--poles", "--no-integral", "--seed", "--evaluations", "--objective",
                                "--coulomb-deflection", "--stiction-ratio", "--corner-min", "--corner-max",
                                "--gain-max-factor", "--ki-min", "--ki-max"})
            if (a.count(f) > 0) throw UsageError(fmt::format("--from takes a design as it is; {} is for synthesis", f));
        opt.objective = design::objective_from_string(o.objective);
        opt.synthesis = o.synthesis;
        opt.synthesis.integral = !o.no_integral;
        opt.discretize.method = model::discretization_from_string(o.discretization);
        if (!o.prewarp.empty()) {
          if (opt.discretize.method != model::Discretization::kTustin)
            throw UsageError("--prewarp is for --discretization tustin");
          if (o.prewarp == "auto")
            opt.discretize.auto_prewarp = true;
          else
            opt.discretize.prewarp_rad_s = io::parse_quantity(o.prewarp, io::Quantity::kAngularFrequency, "--prewarp");
        }
        opt.confidence = app::uncertainty_options(a, o.confidence);
        design::RuntimeSettings runtime{o.output_limit, o.integral_limit, o.sign_change_factor};
        runtime.validate();
        opt.validate();

        const model::PlantSet set = io::read_plant_set(o.plant_file);
        std::optional<model::Compensator> baseline, given;
        if (!o.baseline.empty()) {
          baseline = io::read_compensator(o.baseline);
          if (baseline->name.empty()) baseline->name = std::filesystem::path(o.baseline).stem().string();
        }
        if (!o.from.empty()) {
          given = io::read_compensator(o.from);
          if (given->name.empty()) given->name = std::filesystem::path(o.from).stem().string();
        }
        const bool tty = ::isatty(2) && !o.quiet && !given;
        if (tty)
          opt.synthesis.progress = [&](int n, double best, bool feasible) {
            std::fprintf(stderr, "\r%s: %d evaluations, %s", tool.c_str(), n,
                         feasible ? fmt::format("best objective {:.4g}   ", best).c_str() : "no feasible design yet   ");
          };
        const auto d = design::design_compensator(set.plants, opt, given ? &*given : nullptr, baseline ? &*baseline : nullptr);
        if (tty) std::fprintf(stderr, "\r%-60s\r", "");

        // The gain file, only for a design that passes (or --force).
        report::GainFileNote note{o.output, o.joint, !o.output.empty() && (d.pass() || o.force)};
        if (note.written) {
          model::GainFile g;
          if (o.update && std::filesystem::exists(o.output)) g = io::read_gain_file(o.output);
          design::put_joint(g, design::gain_file_joint(d, opt, runtime, o.joint, o.plant_file));
          io::write_file_atomically(o.output, io::format_gain_file(g));
        }
        // The report names the search bounds by their fields (SynthesisResult::on_bounds): the flags here.
        app::emit("", app::translate(o.json ? report::design_json(d, opt, o.plant_file, note)
                                            : report::design_table(d, opt, o.plant_file, set.plants.size(), o.synthesis.seed, note),
                                     kFieldFlags));

        if (!d.pass() && !o.quiet) app::warn(tool, "check failed: " + d.verdict().binding);
        if (d.pass()) return app::kOk;
        // Synthesis that cannot meet the specs is a numerical outcome (3); a given design that
        // fails is a failed check (1).
        return d.synthesized ? app::kNumerical : app::kCheckFailed;
      },
      kFieldFlags);
}
