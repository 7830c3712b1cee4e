// sweep: the identification experiment: plan the excitation, rehearse it on a plant model,
// analyze a log into a frequency response (man/sweep.1).
#include <cmath>
#include <numbers>
#include <fmt/format.h>

#include "common/tool.hpp"
#include "loopsmith/runtime/hardware.hpp"
#include "loopsmith/error.hpp"
#include "loopsmith/ident/excitation.hpp"
#include "loopsmith/ident/frf.hpp"
#include "loopsmith/ident/rig_sim.hpp"
#include "loopsmith/sim/hydraulic_joint.hpp"
#include "loopsmith/io/atomic_file.hpp"
#include "loopsmith/report/ident_report.hpp"
#include "loopsmith/io/log_csv.hpp"
#include "loopsmith/io/log_mat.hpp"
#include "loopsmith/io/plant_set.hpp"
#include "loopsmith/io/signals_csv.hpp"
#include "loopsmith/io/frf_csv.hpp"
#include "loopsmith/io/units.hpp"
#include "loopsmith/model/plant.hpp"

namespace {

using namespace loopsmith;

struct PlanOptions {
  std::string kind = "stepped";
  ident::SteppedSineOptions stepped;
  ident::ChirpOptions chirp;
  std::string amplitude_text = "200";  ///< counts, or an angle with its unit with --reference
  double amplitude = 0.0;
  double limit = 1000.0;
  double sample_rate_hz = 120.0;
  double w_min = 2.0, w_max = 150.0;
  std::string plant_file, plant_name;
  bool reference = false;
  std::string output;
  std::vector<std::string> levels_text;  ///< --levels: a stepped sine at each amplitude, in turn
  bool amplitude_given = false;   ///< --amplitude was on the command line
};

struct SimOptions {
  std::string excitation;
  std::string plant_file, plant_name;
  ident::RigOptions rig;
  double resolver_counts = 4096.0;
  double sample_rate_hz = 0.0;
  std::string output;
  /// The friction flags (NaN: not given; the plant set's friction, if any); a deflection of 0
  /// removes the plant's friction.
  double coulomb_deflection_rad = std::numeric_limits<double>::quiet_NaN();
  double stiction_ratio = std::numeric_limits<double>::quiet_NaN();
  std::string rig_kind = "linear";  ///< --rig: the plant itself, or a hydraulic joint built from it
  sim::FromPlantOptions hydraulic;  ///< --rig hydraulic: the joint's friction
  bool hydraulic_friction_given = false;
};

struct AnalyzeOptions {
  std::string log;
  model::LogColumns columns;
  std::string method = "auto";
  ident::SteppedSineAnalysisOptions stepped;
  ident::WelchOptions welch;
  double dac_limit = runtime::kDacMaxCounts;
  std::string output, svg;
  bool diagnose = false;  ///< the level diagnosis instead of the response
};

std::string command_line(int argc, char** argv) {
  std::string s;
  for (int i = 0; i < argc; ++i) {
    std::string a = argv[i];
    if (i == 0) a = "sweep";
    if (a.find_first_of(" \"'\\$") != std::string::npos) a = "'" + a + "'";
    s += (i ? " " : "") + a;
  }
  return s;
}

int run_plan(PlanOptions& o, const std::string& made_by) {
  // A command's amplitude is counts (a plain number); a reference's is an angle, with its unit.
  o.amplitude = o.reference ? io::parse_angle(o.amplitude_text, "--amplitude (a reference, --reference)")
                            : app::parse_number(o.amplitude_text, "--amplitude",
                                                "a command amplitude in counts (a plain number; with --reference, an angle)");
  model::Excitation e;
  io::ExcitationProvenance prov;
  const double limit = o.reference ? std::max(o.amplitude, o.limit > 0 && o.limit < o.amplitude ? o.limit : o.amplitude) : o.limit;
  if (o.kind == "stepped") {
    auto& s = o.stepped;
    s.sample_rate_hz = o.sample_rate_hz;
    s.w_min_rad_s = o.w_min;
    s.w_max_rad_s = o.w_max;
    s.amplitude_counts = o.amplitude;
    s.limit_counts = limit;
    model::Plant plant;
    const lti::TransferFunction* model = nullptr;
    if (!o.plant_file.empty()) {
      plant = model::pick_plant(io::read_plant_set(o.plant_file), o.plant_name);
      model = &plant.tf;
    }
    if (o.reference && s.target_amplitude_rad > 0.0)
      throw UsageError("--target-amplitude schedules a command; with --reference give --amplitude in rad");
    if (!o.levels_text.empty()) {
      if (o.amplitude_given) throw UsageError("--levels gives the amplitudes: drop --amplitude");
      if (s.target_amplitude_rad > 0.0) throw UsageError("--levels and --target-amplitude: one sweep's schedule, or levels");
      std::vector<double> levels;
      for (const auto& item : o.levels_text) {
        const double a = o.reference ? io::parse_angle(item, "--levels (references, --reference)")
                                     : app::parse_number(item, "--levels", "command amplitudes in counts, comma separated");
        if (!(a > 0.0)) throw UsageError(fmt::format("--levels: {} is not a positive amplitude", item));
        levels.push_back(a);
      }
      if (levels.size() < 2) throw UsageError("--levels: give at least two amplitudes (one is --amplitude)");
      for (std::size_t i = 0; i < levels.size(); ++i)
        for (std::size_t j = 0; j < i; ++j)
          if (levels[i] == levels[j]) throw UsageError(fmt::format("--levels: {} twice (each level once)", levels[i]));
      const double top = *std::max_element(levels.begin(), levels.end());
      if (o.reference) s.limit_counts = std::max(s.limit_counts, top);
      e = ident::stepped_sine_levels(s, levels);
      prov.levels = levels;
    } else {
      e = ident::stepped_sine(s, model);
    }
    prov.kind = "stepped";
    prov.steps = s.steps;
    prov.w_min_rad_s = s.w_min_rad_s;
    prov.w_max_rad_s = s.w_max_rad_s;
  } else if (o.kind == "chirp") {
    auto& c = o.chirp;
    c.sample_rate_hz = o.sample_rate_hz;
    c.w_min_rad_s = o.w_min;
    c.w_max_rad_s = o.w_max;
    c.amplitude_counts = o.amplitude;
    c.limit_counts = limit;
    e = ident::log_chirp(c);
    prov.kind = "chirp";
    prov.w_min_rad_s = c.w_min_rad_s;
    prov.w_max_rad_s = c.w_max_rad_s;
  } else {
    throw UsageError(fmt::format("--kind {}: use stepped or chirp", o.kind));
  }
  prov.sample_rate_hz = o.sample_rate_hz;
  prov.reference = o.reference;
  prov.made_by = made_by;
  app::emit(o.output, io::format_excitation_csv(e, prov));
  return app::kOk;
}

// sweep sim --rig hydraulic: the plant built as a hydraulic joint (sim::from_plant: its
// linearization in motion is the plant), its own torque friction, the rig's instruments around it.
int run_hydraulic_sim(const SimOptions& o, const model::Plant& plant, const std::vector<double>& e,
                      const std::string& made_by) {
  const bool d_given = !std::isnan(o.coulomb_deflection_rad), r_given = !std::isnan(o.stiction_ratio);
  if (r_given || (d_given && o.coulomb_deflection_rad != 0.0))
    throw UsageError("--coulomb-deflection and --stiction-ratio are the linear rig's friction element: the hydraulic "
                     "joint has friction of its own (--coulomb-fraction, --stiction-fraction)");
  if (plant.friction && !d_given)
    throw UsageError(fmt::format("`{}` has [plant.friction], the linear rig's element, which --rig hydraulic does not "
                                 "simulate (its joint has torque friction of its own): pass --coulomb-deflection 0 to "
                                 "run without it",
                                 plant.name));
  if (plant.delay_s > 0.0)
    throw UsageError(fmt::format("`{}` has a delay of {:g} s: --rig hydraulic simulates none", plant.name, plant.delay_s));
  const sim::FromPlantOptions& h = o.hydraulic;
  if (!(h.coulomb_fraction >= 0.0 && h.stiction_fraction >= h.coulomb_fraction && h.stiction_fraction < 1.0))
    throw UsageError(fmt::format("--coulomb-fraction {:g} and --stiction-fraction {:g}: need 0 <= Coulomb <= stiction < 1 "
                                 "(of the joint's torque capacity)",
                                 h.coulomb_fraction, h.stiction_fraction));
  const sim::HydraulicJointParams p = sim::from_plant(plant.tf, h);
  const auto log = sim::simulate_hydraulic_rig(p, e, o.rig);
  app::emit(o.output, io::format_rig_log_csv(log, {plant.name, o.plant_file, o.rig.sample_rate_hz, made_by, sim::describe(p)}));
  return app::kOk;
}

int run_sim(SimOptions& o, const std::string& made_by) {
  if (!(o.resolver_counts >= 0.0 && std::isfinite(o.resolver_counts)))
    throw UsageError(fmt::format("--resolver-counts {} must not be negative (0: no quantization)", o.resolver_counts));
  if (!(o.rig.kp_counts_per_rad >= 0.0 && std::isfinite(o.rig.kp_counts_per_rad)))
    throw UsageError(fmt::format("--kp {} must be a finite gain, positive for a closed loop (counts/rad)",
                                 o.rig.kp_counts_per_rad));
  const model::Plant plant = model::pick_plant(io::read_plant_set(o.plant_file), o.plant_name);
  const auto table = io::read_log(o.excitation);
  const double T = io::check_uniform_time(table, "t");
  auto& rig = o.rig;
  rig.sample_rate_hz = o.sample_rate_hz > 0 ? o.sample_rate_hz : 1.0 / T;
  rig.resolver_count_rad = o.resolver_counts > 0 ? 2.0 * std::numbers::pi / o.resolver_counts : 0.0;
  const bool closed = rig.kp_counts_per_rad > 0.0;
  const std::vector<double>* e = nullptr;
  if (closed) {
    e = table.find("r");
    if (!e) throw InputError(o.excitation, 1, "closed loop (--kp) needs a reference column `r` (sweep plan --reference)");
  } else {
    e = &table.get("u", "");
  }
  model::require_strictly_proper(plant, o.plant_file);
  if (o.rig_kind == "hydraulic") return run_hydraulic_sim(o, plant, *e, made_by);
  if (o.hydraulic_friction_given)
    throw UsageError("--coulomb-fraction and --stiction-fraction are the hydraulic joint's friction: with --rig hydraulic");
  rig.input_delay_s = plant.delay_s;
  // Friction: the flags, else the plant's [plant.friction] (the flags override it).
  const bool d_given = !std::isnan(o.coulomb_deflection_rad), r_given = !std::isnan(o.stiction_ratio);
  if (r_given && !d_given && !plant.friction)
    throw UsageError("--stiction-ratio needs --coulomb-deflection (or a plant with [plant.friction])");
  if (plant.friction) {
    rig.coulomb_deflection_rad = plant.friction->coulomb_deflection_rad;
    rig.stiction_ratio = plant.friction->stiction_ratio;
  }
  if (d_given) {
    if (!(o.coulomb_deflection_rad >= 0.0))
      throw UsageError(fmt::format("--coulomb-deflection {:g}rad must not be negative (0: no friction)", o.coulomb_deflection_rad));
    rig.coulomb_deflection_rad = o.coulomb_deflection_rad;
    if (!plant.friction) rig.stiction_ratio = 1.0;
  }
  if (r_given) rig.stiction_ratio = o.stiction_ratio;
  const auto log = ident::simulate_rig(plant.tf, *e, rig);
  const std::string out = io::format_rig_log_csv(log, {plant.name, o.plant_file, rig.sample_rate_hz, made_by, {}});
  app::emit(o.output, out);
  return app::kOk;
}

int run_analyze(AnalyzeOptions& o) {
  const auto table = io::read_log(o.log);
  const auto s = io::load_signals(table, o.columns, o.dac_limit);
  if (s.clipped_fraction > 0.0)
    app::warn("sweep", fmt::format("{}: the command is at the DAC limit (|u| >= {:g} counts) for {:.2f} % of the log",
                                   o.log, o.dac_limit, 100.0 * s.clipped_fraction));
  const model::FrequencyResponse f = ident::analyze_log(s, o.method, o.stepped, o.welch);
  const auto diagnosis = ident::level_diagnosis(f);
  if (o.diagnose && !diagnosis)
    throw InputError(o.log, 0, "one level only: --diagnose compares sweeps at several levels (sweep plan --levels)");
  if (!o.svg.empty()) io::write_file_atomically(o.svg, report::frf_bode_svg({f}, "sweep analyze: " + f.method + " estimate"));
  if (diagnosis && !o.diagnose) {
    const std::string summary = report::level_diagnosis_summary(*diagnosis);
    if (!summary.empty())
      app::warn("sweep", fmt::format("{}: the response changes with the level ({:.4g} to {:.4g}): {}; --diagnose shows it", o.log,
                                     diagnosis->low_level, diagnosis->high_level, summary));
  }
  app::emit(o.output, o.diagnose ? report::level_diagnosis_table(*diagnosis) : io::format_frf_csv(f));
  return app::kOk;
}

void add_columns(CLI::App* a, model::LogColumns& c) {
  a->add_option("--time-col", c.time, "time column [s]")->capture_default_str();
  a->add_option("--input-col", c.input, "command column [counts]")->capture_default_str();
  a->add_option("--output-col", c.output, "position column [rad]")->capture_default_str();
  a->add_option("--reference-col", c.reference, "reference column [rad]; present means closed loop")->capture_default_str();
}

}  // namespace

int main(int argc, char** argv) {
  PlanOptions plan;
  SimOptions sim;
  AnalyzeOptions an;
  CLI::App* p = nullptr;
  CLI::App* s = nullptr;
  CLI::App* z = nullptr;
  const std::string made_by = command_line(argc, argv);
  return app::run_tool(
      "sweep", "Swept-sine identification experiments: plan, sim, analyze", argc, argv,
      [&](CLI::App& a) {
        a.require_subcommand(1);
        p = a.add_subcommand("plan", "write the excitation a rig plays (CSV t,u[,w_rad_s])");
        p->fallthrough();  // --version (the tool's) works after the subcommand too
        p->add_option("--kind", plan.kind, "stepped or chirp")->capture_default_str();
        p->add_option("--sample-rate", plan.sample_rate_hz, "rig sample rate [Hz]")->check(app::positive_rate())->capture_default_str();
        p->add_option("--w-min", plan.w_min, "lowest frequency [rad/s]")->capture_default_str();
        p->add_option("--w-max", plan.w_max, "highest frequency [rad/s]")->capture_default_str();
        p->add_option("--amplitude", plan.amplitude_text, "amplitude [counts]; with --reference an angle with its unit (2mrad)")
            ->capture_default_str();
        p->add_option("--limit", plan.limit, "|u| never exceeds this [counts]")->capture_default_str();
        p->add_option("--levels", plan.levels_text,
                      "stepped: the sweep once at each of these amplitudes, in turn (100,200,400; angles with --reference)")
            ->delimiter(',');
        p->add_option("--steps", plan.stepped.steps, "stepped: number of frequencies")->capture_default_str();
        p->add_option("--settle-cycles", plan.stepped.settle_cycles, "stepped: settle cycles")->capture_default_str();
        app::add_quantity(*p, "--settle-min", plan.stepped.settle_min_s, io::Quantity::kDuration, "stepped: shortest settle, with its unit");
        p->add_option("--dwell-cycles", plan.stepped.dwell_cycles, "stepped: measured cycles")->capture_default_str();
        app::add_quantity(*p, "--dwell-min", plan.stepped.dwell_min_s, io::Quantity::kDuration, "stepped: shortest dwell, with its unit");
        p->add_option("--ramp-cycles", plan.stepped.ramp_cycles, "stepped: amplitude ramp [cycles]")->capture_default_str();
        app::add_quantity(*p, "--target-amplitude", plan.stepped.target_amplitude_rad, io::Quantity::kAngle,
                          "stepped: schedule the amplitude for this position amplitude on --plant (e.g. 20mrad)");
        p->add_option("--min-amplitude", plan.stepped.min_amplitude_counts, "stepped: floor of the schedule [counts]")
            ->capture_default_str();
        p->add_option("--plant", plan.plant_file, "plant set TOML for the schedule");
        p->add_option("--plant-name", plan.plant_name, "which plant of --plant (default: the first)");
        app::add_quantity(*p, "--duration", plan.chirp.duration_s, io::Quantity::kDuration, "chirp: length, with its unit");
        app::add_quantity(*p, "--taper", plan.chirp.taper_s, io::Quantity::kDuration, "chirp: raised-cosine taper at each end, with its unit");
        p->add_flag("--reference", plan.reference, "write a closed-loop reference r [rad] instead of u");
        p->add_option("-o,--output", plan.output, "write the CSV here instead of stdout");

        s = a.add_subcommand("sim", "play an excitation through a plant model as the rig records it");

        s->fallthrough();  // --version (the tool's) works after the subcommand too
        s->add_option("excitation", sim.excitation, "excitation CSV (sweep plan)")->required();
        s->add_option("--plant", sim.plant_file, "plant set TOML")->required();
        s->add_option("--plant-name", sim.plant_name, "which plant (default: the first)");
        s->add_option("--sample-rate", sim.sample_rate_hz, "rig rate [Hz] (default: the excitation's)")->check(app::positive_rate());
        s->add_option("--bias", sim.rig.bias_counts, "valve null bias [counts]")->capture_default_str();
        s->add_option("--deadzone", sim.rig.deadzone_counts, "valve overlap, half width [counts]")->capture_default_str();
        s->add_option("--resolver-counts", sim.resolver_counts, "resolver counts a turn (0: no quantization)")
            ->capture_default_str();
        app::add_quantity(*s, "--noise", sim.rig.noise_rad, io::Quantity::kAngle,
                          "position noise, standard deviation, with its unit (0.3mrad)");
        s->add_option("--seed", sim.rig.seed, "noise seed")->capture_default_str();
        app::add_quantity(*s, "--coulomb-deflection", sim.coulomb_deflection_rad, io::Quantity::kAngle,
                          "stick-slip friction through the drive's compliance: Coulomb deflection, with its unit "
                          "(default: the plant's [plant.friction], else none)");
        s->add_option("--stiction-ratio", sim.stiction_ratio, "friction: stiction over Coulomb, >= 1 (default: the plant's, else 1)");
        s->add_option("--rig", sim.rig_kind, "linear (the plant itself) or hydraulic (a valve, oil and friction built from it)")
            ->check(CLI::IsMember({"linear", "hydraulic"}))
            ->capture_default_str();
        s->add_option("--coulomb-fraction", sim.hydraulic.coulomb_fraction,
                      "hydraulic: Coulomb friction over the joint's torque capacity")
            ->capture_default_str()
            ->each([&](const std::string&) { sim.hydraulic_friction_given = true; });
        s->add_option("--stiction-fraction", sim.hydraulic.stiction_fraction,
                      "hydraulic: stiction over the joint's torque capacity")
            ->capture_default_str()
            ->each([&](const std::string&) { sim.hydraulic_friction_given = true; });
        s->add_option("--kp", sim.rig.kp_counts_per_rad, "closed loop: proportional gain [counts/rad] around the plant");
        s->add_option("-o,--output", sim.output, "write the log here instead of stdout");

        z = a.add_subcommand("analyze", "frequency response of a sweep log (CSV w_rad_s,mag_db,phase_deg,coherence,re,im)");

        z->fallthrough();  // --version (the tool's) works after the subcommand too
        z->add_option("log", an.log, "sweep log CSV")->required();
        add_columns(z, an.columns);
        z->add_option("--method", an.method, "auto, stepped or welch")->capture_default_str();
        z->add_option("--discard", an.stepped.discard_fraction, "stepped: settling fraction dropped from each step")
            ->capture_default_str();
        z->add_option("--tolerance", an.stepped.tolerance, "stepped: half-period spread within a step")->capture_default_str();
        z->add_option("--segment", an.welch.segment, "welch: segment length [samples] (0: auto)")->capture_default_str();
        z->add_option("--overlap", an.welch.overlap, "welch: segment overlap")->capture_default_str();
        z->add_option("--dac-limit", an.dac_limit, "warn when |u| reaches this [counts]")->capture_default_str();
        z->add_flag("--diagnose", an.diagnose,
                    "stepped sine at several levels: print how the response changes with the level, and the kind of nonlinearity");
        z->add_option("-o,--output", an.output, "write the CSV here instead of stdout");
        z->add_option("--svg", an.svg, "write a Bode chart to FILE");
      },
      [&]() -> int {
        if (p->parsed()) {
          plan.amplitude_given = p->count("--amplitude") > 0;
          return run_plan(plan, made_by);
        }
        if (s->parsed()) return run_sim(sim, made_by);
        return run_analyze(an);
      },
      app::FieldFlags{{"LogColumns::time", "--time-col"},
                      {"LogAnalysis::method", "--method"},
                      {"LogColumns::input", "--input-col"},
                      {"LogColumns::output", "--output-col"},
                      {"LogColumns::reference", "--reference-col"},
                      {"SteppedSineOptions::sample_rate_hz", "--sample-rate"},
                      {"SteppedSineOptions::w_min_rad_s", "--w-min"},
                      {"SteppedSineOptions::w_max_rad_s", "--w-max"},
                      {"SteppedSineOptions::limit_counts", "--limit"},
                      {"SteppedSineOptions::amplitude_counts", "--amplitude"},
                      {"SteppedSineOptions::steps", "--steps"},
                      {"SteppedSineOptions::ramp_cycles", "--ramp-cycles"},
                      {"SteppedSineOptions::settle_cycles", "--settle-cycles"},
                      {"schedule_plant", "--plant"},
                      {"ChirpOptions::sample_rate_hz", "--sample-rate"},
                      {"ChirpOptions::w_min_rad_s", "--w-min"},
                      {"ChirpOptions::w_max_rad_s", "--w-max"},
                      {"ChirpOptions::limit_counts", "--limit"},
                      {"ChirpOptions::amplitude_counts", "--amplitude"},
                      {"ChirpOptions::duration_s", "--duration"},
                      {"ChirpOptions::taper_s", "--taper"},
                      {"RigOptions::sample_rate_hz", "--sample-rate"},
                      {"SteppedSineAnalysisOptions::discard_fraction", "--discard"},
                      {"WelchOptions::segment", "--segment"},
                      {"WelchOptions::overlap", "--overlap"}});
}
