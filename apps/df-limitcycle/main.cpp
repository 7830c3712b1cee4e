// df-limitcycle: friction limit cycles by describing functions ([HDTS] Fig. 8), their
// stability, and the true cycle they approximate (man/df-limitcycle.1).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fmt/format.h>
#include <numbers>
#include <optional>
#include <tuple>
#include <utility>

#include "common/loop_compensator.hpp"
#include "common/confidence.hpp"
#include "common/tool.hpp"
#include "loopsmith/analysis/friction_from_cycle.hpp"
#include "loopsmith/ident/frf.hpp"
#include "loopsmith/analysis/limit_cycle.hpp"
#include "loopsmith/analysis/uncertainty.hpp"
#include "loopsmith/model/nonlinearity.hpp"
#include "loopsmith/error.hpp"
#include "loopsmith/io/atomic_file.hpp"
#include "loopsmith/io/compensator_file.hpp"
#include "loopsmith/io/log_csv.hpp"
#include "loopsmith/io/log_mat.hpp"
#include "loopsmith/report/limit_cycle_report.hpp"
#include "loopsmith/io/plant_set.hpp"
#include "loopsmith/io/units.hpp"
#include "loopsmith/io/nonlinearity_spec.hpp"
#include "loopsmith/model/plant.hpp"

namespace {
struct Options {
  std::vector<std::string> plant_files;
  std::string compensator_file;
  std::string joint;
  double deflection_rad = 0.001;
  std::vector<double> ratios{1.0, 1.1, 1.25, 1.5, 2.0, 3.0, 5.0, 10.0};
  std::string nonlinearity;
  double sample_rate_hz = 0.0;
  bool exact = false, simulate = false, json = false, quiet = false;
  int resolver_bits = 0;
  double noise_rad = 0.0;
  std::uint64_t noise_seed = 1;
  double hold_rad = 0.0;  ///< --hold: the position the loop holds, read through a resolver
  std::string output, svg;
  double require_max_amplitude_rad = 0.0;
  loopsmith::app::ConfidenceFlags confidence;
  std::string hunt, plant_name;  ///< --hunt LOG: friction from the cycle a log shows (of --plant-name)
  std::string against;           ///< --against LOG: the predicted cycle checked against a hunting log
};

using namespace loopsmith;

// The resolver a hunting log's loop reads the joint through (--resolver-bits, else the gain
// file's), which must be the one the log reads it in (`quantum`, ident::output_quantum of its y):
// whole counts of it, or, for a loop that reads the joint exactly, none (a log in no counts is
// not what a resolver read).
int log_resolver_bits(const Options& o, const CLI::App& a, const io::LoopCompensator& comp, double quantum,
                      const std::string& log) {
  const int bits = a.count("--resolver-bits") ? o.resolver_bits : comp.resolver_bits;
  const double count = analysis::resolver_count_rad(bits);
  if (quantum == 0.0 && count > 0.0)
    throw UsageError(fmt::format("{} reads the joint in no counts, the simulated loop through a {}-bit resolver ({}): the "
                                 "loop's reading cannot be the log's; give --resolver-bits 0 for a log of the joint itself",
                                 log, bits, a.count("--resolver-bits") ? "--resolver-bits" : "the gain file's resolver_bits"));
  if (quantum > 0.0 && !(std::abs(count / quantum - 1.0) < 1e-3))
    throw UsageError(fmt::format("{} reads the joint in counts of {:.6g} mrad (a {:.3g}-bit resolver), the simulated loop {}: "
                                 "give --resolver-bits for the rig's resolver",
                                 log, quantum * 1e3, std::log2(2.0 * std::numbers::pi / quantum),
                                 count > 0.0 ? fmt::format("in counts of {:.6g} mrad", count * 1e3) : "exactly"));
  return bits;
}

// df-limitcycle --hunt: d and r from a log of the joint hunting at rest under the compensator
// (analysis::friction_from_cycle on the loop as it runs: the gain file's sections and rules, the
// resolver the log reads the joint through).
int run_hunt(const Options& o, const CLI::App& a, const io::LoopCompensator& comp) {
  for (const char* f : {"--coulomb-deflection", "--ratios", "--nonlinearity", "--exact", "--simulate", "--confidence",
                        "--require-max-amplitude", "--svg", "--noise", "--hold"})
    if (a.count(f)) throw UsageError(fmt::format("--hunt finds the friction: {} is for the other analyses", f));
  if (!(o.sample_rate_hz > 0.0))
    throw UsageError("--hunt needs the loop's rate: --sample-rate, or a gain file as -c (the loop as it runs)");
  const model::Plant plant = model::pick_plant({o.plant_files.front(), io::read_plant_sets(o.plant_files)}, o.plant_name);
  const auto log = io::read_log(o.hunt);
  const double T = io::check_uniform_time(log, "t");
  const auto y = log.get("y", "");
  const auto measured = analysis::measure_hunting(y, T, o.hunt);
  analysis::CycleSimOptions so;
  so.sample_rate_hz = o.sample_rate_hz;
  so.discrete = comp.discrete;
  so.servo = comp.servo;
  so.resolver_bits = log_resolver_bits(o, a, comp, ident::output_quantum(y), o.hunt);  // the loop reads the joint as the log does
  if (const auto* r = log.find("r")) so.reference_rad = analysis::held_reference(*r, o.hunt);  // where on the counts
  so.input_delay_s = plant.delay_s + comp.loop_delay_s(o.sample_rate_hz);
  const auto found = analysis::friction_from_cycle(comp.continuous, plant.tf, measured, so);
  // A plant set that carries the joint's friction (fit-plant --friction's, from a sweep) is checked
  // against the hunting log's: two estimates of one friction.
  std::optional<analysis::FrictionAgreement> agreement;
  if (plant.friction) agreement = analysis::compare_friction(found, *plant.friction);
  const auto* a_ptr = agreement ? &*agreement : nullptr;
  app::emit(o.output, o.json ? report::hunt_json(plant.name, o.hunt, measured, found, a_ptr)
                             : report::hunt_table(plant.name, o.hunt, measured, found, a_ptr));
  if (agreement && !agreement->agrees) {
    app::warn("df-limitcycle", "check failed: " + agreement->verdict);
    return app::kCheckFailed;
  }
  return app::kOk;
}
// df-limitcycle --against: the log's cycle, the count it reads the joint in and the position it
// holds, once the loop's rate, its one friction and the resolver it reads the joint through agree
// with the log.
struct HuntingLog {
  analysis::HuntingCycle cycle;
  double quantum_rad = 0.0;
  std::optional<double> reference_rad;  ///< the log's r over the measured half, where it has one
};
HuntingLog read_hunting_log(const Options& o, const CLI::App& a, const io::LoopCompensator& comp) {
  if (!(o.sample_rate_hz > 0.0)) throw UsageError("--against checks the loop as it runs: --sample-rate, or a gain file as -c");
  for (const char* f : {"--confidence", "--exact"})
    if (a.count(f)) throw UsageError(fmt::format("--against checks one simulated cycle: {} is for the other analyses", f));
  const auto log = io::read_log(o.against);
  const auto y = log.get("y", "");
  HuntingLog h{analysis::measure_hunting(y, io::check_uniform_time(log, "t"), o.against), ident::output_quantum(y), {}};
  log_resolver_bits(o, a, comp, h.quantum_rad, o.against);
  if (const auto* r = log.find("r")) h.reference_rad = analysis::held_reference(*r, o.against);
  return h;
}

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
        a.add_option("-c,--compensator", o.compensator_file,
                     "compensator TOML, or a gain file (its sections are checked, at its rate)")->required();
        a.add_option("--joint", o.joint, "with a gain file as -c: the joint whose sections are checked (default: the only one)");
        app::add_quantity(a, "--coulomb-deflection", o.deflection_rad, io::Quantity::kAngle,
                          "Coulomb deflection d = F_c/k, with its unit (1mrad, 0.057deg)");
        a.add_option("--ratios", o.ratios, "stiction/Coulomb ratios, comma separated (>= 1)")->delimiter(',');
        a.add_option("--nonlinearity", o.nonlinearity,
                     "another element instead: relay:M, hysteresis:M,h, deadzone:D, saturation:A, backlash:B, "
                     "stick-slip:D,R, table:x:y,...");
        a.add_option("--sample-rate", o.sample_rate_hz, "analyze the loop as it runs at this rate [Hz]")->check(app::positive_rate());
        a.add_flag("--exact", o.exact,
                   "also the true periodic orbit (shooting; an unstable one no orbit closes, as an edge; through a resolver, "
                   "the orbit the loop settles into; needs --sample-rate)");
        a.add_flag("--simulate", o.simulate, "also run the loop in time from each cycle and measure it (needs --sample-rate)");
        a.add_option("--resolver-bits", o.resolver_bits, "--simulate, --exact, --hunt, --against: the loop reads the joint through a resolver of N bits a turn (0: exactly)")
            ->capture_default_str();
        app::add_quantity(a, "--noise", o.noise_rad, io::Quantity::kAngle, "--simulate, --exact: measurement noise, standard deviation, with its unit (--exact: does the noisy loop keep the orbit)");
        a.add_option("--noise-seed", o.noise_seed, "--simulate, --exact: the noise's seed")->capture_default_str();
        app::add_quantity(a, "--hold", o.hold_rad, io::Quantity::kAngle,
                          "--simulate, --exact through a resolver: the position the loop holds, with its unit (where its "
                          "cycle sits among the counts; default 0, a count's centre)");
        a.add_option("--hunt", o.hunt,
                     "a log (t, y) of the joint hunting at rest under -c: find the friction d and r that make the loop "
                     "settle into its cycle (exit 1 unless the plant set's own friction, where it has one, agrees)");
        a.add_option("--against", o.against,
                     "a log (t, y) of the joint hunting at rest under -c: exit 1 unless the predicted cycle (the loop as it "
                     "runs, simulated) is the log's within 10 % in amplitude and frequency");
        a.add_option("--plant-name", o.plant_name, "--hunt, --against: the hunting joint's plant (default: the first)");
        a.add_flag("--json", o.json, "print one JSON document instead of the table");
        a.add_option("-o,--output", o.output, "write the table or JSON here instead of stdout");
        a.add_option("--svg", o.svg, "write the Nichols chart with the -1/N curves (Fig. 8, 9) to FILE");
        app::add_confidence_flags(a, o.confidence, "each cycle's amplitude");
        app::add_quantity(a, "--require-max-amplitude", o.require_max_amplitude_rad, io::Quantity::kAngle,
                          "exit 1 when a stable cycle's amplitude at the element input exceeds ANGLE (e.g. 2mrad)");
        a.add_flag("-q,--quiet", o.quiet, "do not list failed checks on stderr");
      },
      [&]() -> int {
        const double d = o.deflection_rad;
        if (!(d > 0.0 && std::isfinite(d)))
          throw UsageError(fmt::format("--coulomb-deflection {:g}rad must be a positive angle", d));
        if (ap->count("--ratios") && o.ratios.empty()) throw UsageError("--ratios is empty: give at least one ratio");
        for (double r : o.ratios) {
          if (!std::isfinite(r)) throw UsageError(fmt::format("--ratios: {} is not a finite ratio", r));
          if (!(r >= 1.0))
            throw UsageError(fmt::format("--ratios: {} is below 1 (stiction is at least the Coulomb friction)", r));
        }
        if (!o.nonlinearity.empty() && (ap->count("--ratios") || ap->count("--coulomb-deflection")))
          throw UsageError("--nonlinearity replaces the stick-slip family: drop --ratios and --coulomb-deflection");
        const bool check_amplitude = ap->count("--require-max-amplitude") > 0;
        if (check_amplitude && !(o.require_max_amplitude_rad > 0.0))
          throw UsageError("--require-max-amplitude must be positive");
        const auto flag_elements = o.nonlinearity.empty()
                                       ? analysis::stick_slip_family(d, o.ratios)
                                       : std::vector<analysis::ElementCase>{{io::parse_nonlinearity(o.nonlinearity, "--nonlinearity"), 0.0}};
        const bool flags_set = ap->count("--coulomb-deflection") || ap->count("--ratios") || ap->count("--nonlinearity");
        if (!o.hunt.empty()) return run_hunt(o, *ap, app::read_loop_compensator(o.compensator_file, o.joint, &o.sample_rate_hz));
        const bool against = !o.against.empty();
        if (ap->count("--plant-name") && !against)
          throw UsageError("--plant-name picks the hunting joint's plant: with --hunt or --against");
        std::vector<model::Plant> plants = io::read_plant_sets(o.plant_files);
        const io::LoopCompensator comp = app::read_loop_compensator(o.compensator_file, o.joint, &o.sample_rate_hz);
        std::optional<HuntingLog> hunting;
        if (against) {
          if (!o.nonlinearity.empty() || (!plants[0].friction && !flags_set) || (flags_set && flag_elements.size() != 1) ||
              (flags_set && !ap->count("--coulomb-deflection")))
            throw UsageError("--against checks one friction: the plant set's [plant.friction], or --coulomb-deflection with one "
                             "--ratios");
          plants = {model::pick_plant({o.plant_files.front(), plants}, o.plant_name)};
          hunting = read_hunting_log(o, *ap, comp);
          o.simulate = true;
        }
        analysis::LimitCycleAnalysisOptions ao;
        ao.sample_rate_hz = o.sample_rate_hz;
        ao.discrete = comp.discrete;
        ao.servo = comp.servo;  // a gain file's anti-windup and command limit: the loop that runs
        ao.exact = o.exact;
        ao.simulate = o.simulate;
        // The simulated loop and the exact orbit read the joint as the gain file's loop does:
        // through its resolver, unless --resolver-bits says otherwise (0: exactly).
        ao.resolver_bits = ap->count("--resolver-bits") || !(o.simulate || o.exact) ? o.resolver_bits : comp.resolver_bits;
        ao.noise_rad = o.noise_rad;
        ao.seed = o.noise_seed;
        if (hunting && hunting->reference_rad) ao.reference_rad = *hunting->reference_rad;  // where the log's cycle sits on the counts
        if (ap->count("--hold")) {
          if (against) throw UsageError("--against holds the log's reference r: --hold is for the other analyses");
          if (ao.resolver_bits == 0)
            throw UsageError("--hold places the cycle among the resolver's counts: with --simulate or --exact through a "
                             "resolver (--resolver-bits, or a gain file's resolver_bits)");
          ao.reference_rad = o.hold_rad;
        }
        ao.curves = !o.svg.empty();
        ao.loop_delay_s = comp.loop_delay_s(o.sample_rate_hz);
        // Each plant's friction: the plant set's [plant.friction] where it has one, unless the flags
        // set the elements (they then hold for every plant); the flags' family (or its defaults) else.
        std::vector<std::vector<analysis::ElementCase>> elements;
        std::vector<std::string> overridden;
        for (const auto& p : plants) {
          if (p.friction && !flags_set) {
            elements.push_back(analysis::stick_slip_family(p.friction->coulomb_deflection_rad, {p.friction->stiction_ratio}));
          } else {
            if (p.friction) overridden.push_back(p.name);
            elements.push_back(flag_elements);
          }
        }
        if (!overridden.empty() && !o.quiet) {
          std::string names;
          for (const auto& n : overridden) names += (names.empty() ? "" : ", ") + n;
          app::warn(tool, "the friction flags override the plant set's [plant.friction] of " + names);
        }
        const auto a = analysis::analyze_limit_cycles(plants, comp.continuous, elements, ao);
        if (!o.svg.empty())
          io::write_file_atomically(o.svg, report::limit_cycle_svg(a.loops, a.critical, a.cases,
                                                                    "Friction limit cycles: loops and -1/N(A), " +
                                                                        (flags_set || std::none_of(plants.begin(), plants.end(), [](const model::Plant& p) { return p.friction.has_value(); })
                                                                             ? fmt::format("d = {:g} mrad", d * 1e3)
                                                                             : std::string("friction from the plant set"))));
        std::optional<analysis::CycleUncertaintyResult> intervals;
        if (const auto uo_opt = app::uncertainty_options(*ap, o.confidence)) {
          const analysis::UncertaintyOptions& uo = *uo_opt;
          intervals = analysis::analyze_cycle_uncertainty(plants, comp.continuous, ao, a, uo);
        }
        const analysis::CycleUncertaintyResult* iv = intervals ? &*intervals : nullptr;
        std::optional<analysis::HuntingCheck> hc;
        if (hunting)
          hc = analysis::check_hunting(a.cases.front(), hunting->cycle, hunting->quantum_rad, hunting->reference_rad.has_value());
        app::emit(o.output, o.json ? report::limit_cycle_json(a.cases, o.sample_rate_hz, iv,
                                                              hc ? report::hunting_check_json(plants[0].name, o.against, *hc) : "")
                                   : report::limit_cycle_table(a.cases, o.exact, o.simulate, iv) +
                                         (hc ? report::hunting_check_text(plants[0].name, o.against, *hc) : ""));
        auto fails = !check_amplitude ? std::vector<std::string>{}
                     : intervals      ? analysis::check_limit_cycles(*intervals, a, o.require_max_amplitude_rad)
                                      : analysis::check_limit_cycles(a, o.require_max_amplitude_rad);
        if (hc && !hc->passed) fails.push_back(fmt::format("{} against {}: {}", plants[0].name, o.against, hc->verdict));
        if (!o.quiet)
          for (const auto& f : fails) app::warn(tool, "check failed: " + f);
        return fails.empty() ? app::kOk : app::kCheckFailed;
      },
      {{"LimitCycleAnalysisOptions::sample_rate_hz", "--sample-rate"},
       {"LimitCycleAnalysisOptions::noise_rad", "--noise"},
       {"LimitCycleAnalysisOptions::resolver_bits", "--resolver-bits"},
       {"LimitCycleAnalysisOptions::reference_rad", "--hold"},
       {"LimitCycleAnalysisOptions::simulate", "--simulate"},
       {"LimitCycleAnalysisOptions::exact", "--exact"},
       {"UncertaintyOptions::confidence", "--confidence"},
       {"UncertaintyOptions::samples", "--samples"}});
}
