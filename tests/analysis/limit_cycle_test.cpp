#include "loopsmith/analysis/limit_cycle.hpp"

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <tuple>
#include <unistd.h>
#include <numbers>

#include "loopsmith/analysis/cycle_simulation.hpp"
#include "loopsmith/analysis/friction_from_cycle.hpp"
#include "loopsmith/io/compensator_file.hpp"
#include "loopsmith/io/gain_file.hpp"
#include "loopsmith/lti/discretize.hpp"
#include "loopsmith/model/gains.hpp"
#include "loopsmith/runtime/hardware.hpp"
#include "loopsmith/runtime/servo_comp.hpp"
#include "loopsmith/io/plant_set.hpp"
#include "loopsmith/model/nonlinearity.hpp"
#include "loopsmith/model/plant.hpp"
#include "loopsmith/report/limit_cycle_report.hpp"
#include "analysis/oscillation.hpp"
#include "servo_loop_reference.hpp"
#include "test_util.hpp"

using namespace loopsmith;

namespace {
model::PlantSet table1() { return io::read_plant_set(test::data_path("titan2/elbow_plants.toml")); }
model::Compensator eq1() { return io::read_compensator(test::data_path("titan2/eq1_compensator.toml")); }
analysis::LoopFunction third(double K) {
  // K / (s (s + 1)(s + 2)): the classic relay / saturation example, phase -180 at sqrt(2), |L| = K/6 there.
  return analysis::LoopFunction(lti::zpk(lti::TransferFunction(lti::Polynomial{K}, lti::Polynomial{1.0, 3.0, 2.0, 0.0})));
}
// The loop as a gain file runs it: its sections at its rate, its servo's rules.
// The elbow's loop as Eq. 1's gain file runs it: the Table 1 plants, the file's compensator and
// the runtime servo's configuration for the tests' own loop.
struct Eq1GainFile {
  model::PlantSet set = table1();
  std::string file = test::data_path("../tests/apps/nichols/inputs/eq1_matched_gains.toml");
  io::LoopCompensator lc = io::read_loop_compensator(file, "");
  model::GainFile g = io::read_gain_file(file);
  runtime::ServoCompConfig cfg = model::servo_config(g.joints[0]);
};

analysis::CycleSimOptions as_it_runs(const io::LoopCompensator& lc) {
  analysis::CycleSimOptions so;
  so.sample_rate_hz = lc.sample_rate_hz;
  so.discrete = lc.discrete;
  so.servo = lc.servo;
  return so;
}
}  // namespace

TEST_CASE("limit cycles: the reference cycles of plant 1 with Eq. 1, d = 1 mrad") {
  const auto L = analysis::make_loop(eq1().tf, table1().plants[0].tf, 0.0);
  const auto r1 = analysis::find_limit_cycles(*model::make_stick_slip(0.001, 1.0), L, {});
  REQUIRE(r1.cycles.size() == 1);
  CHECK(r1.cycles[0].stable);
  CHECK(r1.cycles[0].amplitude_rad == Approx(1.149e-3).epsilon(5e-4));
  CHECK(r1.cycles[0].w_rad_s == Approx(0.313).epsilon(2e-3));  // given to three digits
  const auto r10 = analysis::find_limit_cycles(*model::make_stick_slip(0.001, 10.0), L, {});
  REQUIRE(r10.cycles.size() == 1);
  CHECK(r10.cycles[0].stable);
  CHECK(r10.cycles[0].amplitude_rad == Approx(5.585e-3).epsilon(2e-4));
  CHECK(r10.cycles[0].w_rad_s == Approx(1.675).epsilon(3e-4));
}

TEST_CASE("limit cycles: every cycle of the Fig. 8 family solves 1 + N L = 0 to 1e-12") {
  const auto set = table1();
  const auto c = eq1();
  for (double T : {0.0, 1.0 / 120.0})
    for (const auto& p : set.plants) {
      const auto L = analysis::make_loop(c.tf, p.tf, T);
      for (double r : {1.0, 1.1, 1.25, 1.5, 2.0, 3.0, 5.0, 10.0}) {
        const auto e = model::make_stick_slip(0.001, r);
        const auto res = analysis::find_limit_cycles(*e, L, {});
        REQUIRE_FALSE(res.cycles.empty());
        for (const auto& y : res.cycles) {
          CHECK(std::abs(1.0 + model::describing_function(*e, y.amplitude_rad) * L.at(y.w_rad_s)) < 1e-12);
          CHECK(y.joint_amplitude_rad == Approx(y.amplitude_rad - 0.001));
        }
        // Larger stiction, larger cycle (the paper's reading of Fig. 8).
        CHECK(res.cycles.back().amplitude_rad > 0.001 * (1 + r) / 2);
      }
    }
}

TEST_CASE("limit cycles: Loeb's criterion on the textbook cases") {
  // Relay M = 1 around K/(s(s+1)(s+2)), K = 3: N(A) = 4/(pi A) = 6/K at w = sqrt(2), a stable cycle.
  const auto relay = analysis::find_limit_cycles(*model::make_relay(1.0), third(3.0), {});
  REQUIRE(relay.cycles.size() == 1);
  CHECK(relay.cycles[0].w_rad_s == Approx(std::sqrt(2.0)).epsilon(1e-10));
  CHECK(relay.cycles[0].amplitude_rad == Approx(4.0 * 3.0 / (6.0 * std::numbers::pi)).epsilon(1e-10));
  CHECK(relay.cycles[0].stable);
  // Saturation around a loop that is unstable when linear (K = 60 > 6): a stable cycle where N(A) = 0.1.
  const auto sat = analysis::find_limit_cycles(*model::make_saturation(1.0), third(60.0), {});
  REQUIRE(sat.cycles.size() == 1);
  CHECK(sat.cycles[0].stable);
  CHECK(std::abs(model::describing_function(*model::make_saturation(1.0), sat.cycles[0].amplitude_rad) - 0.1) < 1e-10);
  // Deadzone around the same loop: N grows with A, so the cycle where N = 0.1 is unstable.
  const auto dz = analysis::find_limit_cycles(*model::make_deadzone(1.0), third(60.0), {});
  REQUIRE(dz.cycles.size() == 1);
  CHECK_FALSE(dz.cycles[0].stable);
}

TEST_CASE("limit cycles: no crossing is reported with the closest approach") {
  // Saturation (N <= 1) around a loop stable with 6 dB of gain margin never meets -1/N.
  const auto r = analysis::find_limit_cycles(*model::make_saturation(1.0), third(3.0), {});
  CHECK(r.cycles.empty());
  CHECK(r.closest_approach_db == Approx(-20.0 * std::log10(2.0)).margin(0.05));  // -6 dB at -180 deg
  CHECK(r.closest_w_rad_s == Approx(std::sqrt(2.0)).epsilon(0.01));
}

TEST_CASE("limit cycles: the exact orbit's verdict is what simulations started off it do, on every Table 1 plant at ratios 1.5, 3 and 10") {
  // The sampled loop's stick-slip orbits are unstable on their own pattern of sample events
  // (multipliers 2 to 150) while the loop stays in a narrow band around them: the verdict is the
  // band's, checked here by runs the test starts itself, 10 % above and below the orbit (from the
  // cycle's first harmonic, not the tool's 2 % scaling of the orbit's state).
  const auto set = table1();
  const auto c = eq1();
  const double T = 1.0 / 120.0;
  analysis::CycleSimOptions so;
  int found = 0;
  for (const auto& p : set.plants) {
    const auto L = analysis::make_loop(c.tf, p.tf, T);
    for (double r : {1.5, 3.0, 10.0}) {
      const auto e = model::make_stick_slip(0.001, r);
      const auto res = analysis::find_limit_cycles(*e, L, {});
      REQUIRE(res.cycles.size() == 1);
      const auto& df = res.cycles[0];
      const auto sim = analysis::simulate_cycle(c, p.tf, *e, df, so);
      const auto ex = analysis::exact_cycle(c, p.tf, *e, df, so);
      INFO(p.name << " r=" << r << ": " << ex.note);
      REQUIRE(sim.found);
      // Where the loop settles, orbit or not: a band, which the run from the prediction is in.
      REQUIRE(ex.band_high_rad > 0.0);
      CHECK(ex.band_low_rad <= ex.band_high_rad);
      CHECK(ex.band_high_rad < 1.02 * ex.band_low_rad);
      CHECK(sim.band_low_rad > 0.99 * ex.band_low_rad);
      CHECK(sim.band_high_rad < 1.01 * ex.band_high_rad);
      // The frequency is where the first harmonic errs: at r = 3 and 10 it is 15 to 20 % low.
      if (r >= 3.0) {
        CHECK(sim.w_rad_s > 1.10 * df.w_rad_s);
        CHECK(sim.w_rad_s < 1.25 * df.w_rad_s);
      }
      CHECK(df.amplitude_rad == Approx(sim.amplitude_rad).epsilon(0.10));
      if (!ex.found) {
        CHECK(ex.quasi_periodic);
        CHECK_THAT(ex.note, Catch::Contains("quasi-periodic band"));
        continue;
      }
      ++found;
      CHECK(ex.amplitude_rad == Approx(sim.amplitude_rad).epsilon(0.02));
      CHECK(ex.w_rad_s == Approx(sim.w_rad_s).epsilon(0.02));
      CHECK(ex.stable);
      for (double f : {0.9, 1.1}) {
        analysis::LimitCycle start = df;
        start.amplitude_rad = f * ex.amplitude_rad;
        start.w_rad_s = ex.w_rad_s;
        const auto off = analysis::simulate_cycle(c, p.tf, *e, start, so);
        INFO("started at " << f << " of the orbit");
        REQUIRE(off.found);
        CHECK(off.band_low_rad > 0.99 * ex.band_low_rad);
        CHECK(off.band_high_rad < 1.01 * ex.band_high_rad);
        CHECK(off.w_rad_s == Approx(ex.w_rad_s).epsilon(0.01));
      }
      if (ex.max_multiplier >= 1.0) CHECK_THAT(ex.note, Catch::Contains("unstable on its pattern of sample events"));
    }
  }
  CHECK(found >= 9);  // 10 of the 12 close after a whole number of samples
}

TEST_CASE("limit cycles: an unstable cycle is one that simulations leave, both ways") {
  // A conditionally stable loop, 0.7 (s + 1)^2 / ((s/20 + 1)^2 s^3) at 100 Hz (stable, gain
  // margin -1 dB: less gain destabilizes it), around an element of gain 1 up to 1 rad and 0.8
  // beyond: small oscillations die out, large ones grow, and the cycle between (N = 0.90) is
  // unstable by Loeb's criterion. Started 10 % inside it the loop comes to rest; 10 % outside, it
  // grows away (and is not reported as a settled cycle).
  const auto comp = io::parse_compensator("[compensator]\ngain = 0.7\nzeros_rad_s = [1.0, 1.0]\npoles_rad_s = [20.0, 20.0]\n",
                                          "lead.toml");
  const lti::TransferFunction plant(lti::Polynomial{1.0}, lti::Polynomial{1.0, 0.0, 0.0, 0.0});
  const auto L = analysis::make_loop(comp.tf, plant, 0.01);
  const auto e = model::make_piecewise_linear({{1.0, 1.0}, {2.0, 1.8}});
  const auto res = analysis::find_limit_cycles(*e, L, {});
  REQUIRE(res.cycles.size() == 1);
  const auto& df = res.cycles[0];
  CHECK_FALSE(df.stable);
  analysis::CycleSimOptions so;
  so.sample_rate_hz = 100.0;
  analysis::LimitCycle start = df;
  start.amplitude_rad = 0.9 * df.amplitude_rad;
  const auto in = analysis::simulate_cycle(comp, plant, *e, start, so);
  CHECK_FALSE(in.found);
  CHECK(in.note == "the loop came to rest");
  start.amplitude_rad = 1.1 * df.amplitude_rad;
  const auto out = analysis::simulate_cycle(comp, plant, *e, start, so);
  CHECK_FALSE(out.found);
  CHECK(out.note == "the oscillation grows without settling");
  // And the stable side of the same machinery: the Table 1 loop's cycle, started 10 % off, is kept.
  const auto set = table1();
  const auto c = eq1();
  const auto ss = model::make_stick_slip(0.001, 3.0);
  const auto res1 = analysis::find_limit_cycles(*ss, analysis::make_loop(c.tf, set.plants[0].tf, 1.0 / 120.0), {});
  REQUIRE(res1.cycles.size() == 1);
  CHECK(res1.cycles[0].stable);
  for (double f : {0.9, 1.1}) {
    analysis::LimitCycle st = res1.cycles[0];
    st.amplitude_rad *= f;
    CHECK(analysis::simulate_cycle(c, set.plants[0].tf, *ss, st, {}).found);
  }
}

TEST_CASE("limit cycles: an unstable cycle no whole number of samples closes is the edge a loop written by hand finds") {
  // The conditionally stable loop above, with its element and with saturation at 1 rad. No
  // orbit closes after a whole number of samples (a piecewise-linear element's cycle is an
  // invariant curve of the sampled loop: its frequency is the loop's own), so the tool tracks the
  // edge between runs that come to rest and runs that grow. The reference: the same edge in a loop
  // written out here by hand (Tustin's sections of 0.7 ((s + 1)/(s/20 + 1))^2 derived by hand,
  // the exact ZOH of 1/s^3, the memoryless element at the samples), from the plant at rest at
  // x = a, a bisected between rest and growth; its run along the cycle measured from upward zero
  // crossings, and the two sides' runs' parting a period over the run's second half.
  const auto comp = io::parse_compensator("[compensator]\ngain = 0.7\nzeros_rad_s = [1.0, 1.0]\npoles_rad_s = [20.0, 20.0]\n",
                                          "lead.toml");
  const lti::TransferFunction plant(lti::Polynomial{1.0}, lti::Polynomial{1.0, 0.0, 0.0, 0.0});
  const double T = 0.01;
  analysis::CycleSimOptions so;
  so.sample_rate_hz = 1.0 / T;
  const auto gain_08 = [](double x) { return std::abs(x) <= 1.0 ? x : std::copysign(1.0 + 0.8 * (std::abs(x) - 1.0), x); };
  const auto saturation = [](double x) { return std::clamp(x, -1.0, 1.0); };
  const std::shared_ptr<const model::Nonlinearity> pwl = model::make_piecewise_linear({{1.0, 1.0}, {2.0, 1.8}}),
                                                    sat = model::make_saturation(1.0);
  for (const auto& elements : {std::pair{pwl, std::function<double(double)>(gain_08)},
                                std::pair{sat, std::function<double(double)>(saturation)}}) {
    const auto& tool_element = elements.first;
    const auto& hand_element = elements.second;  // named, not bound: clang 14's lambdas capture no bindings
    const auto res = analysis::find_limit_cycles(*tool_element, analysis::make_loop(comp.tf, plant, T), {});
    REQUIRE(res.cycles.size() == 1);
    const auto& df = res.cycles[0];
    CHECK_FALSE(df.stable);
    // Section (s + 1)/(s/20 + 1) by Tustin, s = (2/T)(z - 1)/(z + 1).
    const double den = 0.1 / T + 1.0, b0 = (2.0 / T + 1.0) / den, b1 = (1.0 - 2.0 / T) / den, a1 = (1.0 - 0.1 / T) / den;
    struct Hand {
      double x[3] = {0.0, 0.0, 0.0}, e1 = 0.0, m1 = 0.0, n1 = 0.0;  // the plant; each section's last input and output
    };
    const auto step = [&](Hand& h) {
      const double e = -hand_element(h.x[0]);
      const double m = b0 * e + b1 * h.e1 - a1 * h.m1;
      const double n = b0 * m + b1 * h.m1 - a1 * h.n1;
      const double u = 0.7 * n;
      h.e1 = e;
      h.m1 = m;
      h.n1 = n;
      const double x0 = h.x[0] + T * h.x[1] + T * T / 2.0 * h.x[2] + T * T * T / 6.0 * u;
      const double x1 = h.x[1] + T * h.x[2] + T * T / 2.0 * u;
      h.x[2] += T * u;
      h.x[0] = x0;
      h.x[1] = x1;
    };
    const auto fate = [&](double a) {  // -1 rest, +1 growth
      Hand h;
      h.x[0] = a;
      for (int k = 0; k < 200000; ++k) {
        step(h);
        if (std::abs(h.x[0]) > 2.0 * df.amplitude_rad) return 1;
        if (k > 20000 && std::abs(h.x[0]) + std::abs(h.x[1]) + std::abs(h.x[2]) < 1e-3) return -1;
      }
      return 0;
    };
    double lo = 0.5 * df.amplitude_rad, hi = 2.0 * df.amplitude_rad;
    REQUIRE(fate(lo) == -1);
    REQUIRE(fate(hi) == 1);
    for (int it = 0; it < 60 && hi - lo > 4e-16 * hi; ++it) (fate(0.5 * (lo + hi)) < 0 ? lo : hi) = 0.5 * (lo + hi);
    Hand hl, hh;
    hl.x[0] = lo;
    hh.x[0] = hi;
    std::vector<double> ups, amps, gaps;  // each period's: its peak |x|, the runs' greatest gap in x
    double prev = hl.x[0], peak = 0.0, gap_peak = 0.0;
    for (long k = 0; k < 400000 && std::abs(hh.x[0] - hl.x[0]) < 1e-4; ++k) {
      step(hl);
      step(hh);
      peak = std::max(peak, std::abs(hl.x[0]));
      gap_peak = std::max(gap_peak, std::abs(hh.x[0] - hl.x[0]));
      if (prev < 0.0 && hl.x[0] >= 0.0) {
        ups.push_back(static_cast<double>(k) - hl.x[0] / (hl.x[0] - prev));
        amps.push_back(peak);
        gaps.push_back(gap_peak);
        peak = gap_peak = 0.0;
      }
      prev = hl.x[0];
    }
    REQUIRE(amps.size() >= 20);
    double a_ref = 0.0;  // from the fifth period on (the start's other directions gone)
    for (std::size_t i = 5; i < amps.size(); ++i) a_ref += amps[i] / static_cast<double>(amps.size() - 5);
    const double period_ref = (ups.back() - ups[4]) / static_cast<double>(ups.size() - 5);
    const double w_ref = 2.0 * std::numbers::pi / (period_ref * T);
    const std::size_t half = gaps.size() / 2;
    const double m_ref = std::pow(gaps.back() / gaps[half], 1.0 / static_cast<double>(gaps.size() - 1 - half));
    const auto x = analysis::exact_cycle(comp, plant, *tool_element, df, so);
    INFO(tool_element->name() << ": exact " << x.amplitude_rad << " rad at " << x.w_rad_s << " rad/s, |m| " << x.max_multiplier
                              << "; by hand " << a_ref << " rad at " << w_ref << " rad/s over " << amps.size()
                              << " periods, |m| " << m_ref << "; " << x.note);
    REQUIRE(x.found);
    CHECK_FALSE(x.stable);
    CHECK(x.quasi_periodic);
    CHECK(x.amplitude_rad == Approx(a_ref).epsilon(1e-4));
    CHECK(x.w_rad_s == Approx(w_ref).epsilon(1e-4));
    CHECK(x.max_multiplier == Approx(m_ref).epsilon(0.02));  // 0.1 % and 0.8 %: the hand's rate is over 80 and 13 periods
    CHECK(x.max_multiplier > 1.0);
    // The describing function's cycle is within 1 % (the element's harmonics).
    CHECK(x.amplitude_rad == Approx(df.amplitude_rad).epsilon(0.01));
  }
}

TEST_CASE("limit cycles: read through a resolver the exact orbit is the servo's") {
  // The loop as it runs under Eq. 1's gain file, reading the joint through a 12-bit resolver and
  // holding a count's centre or 5 deg (56.89 counts): the tool's exact orbit (the loop settled,
  // its reading repeating sample for sample; or, where it never repeats, the band it keeps)
  // against the reference loop written out here (the runtime's ServoComp and DAC, 64 substeps a
  // sample, the element moved at each, the joint in its own coordinates), measured as a hunting
  // log is: the reading's amplitude and frequency. Held at a count's centre every one of these
  // loops has an orbit; off it, where the cycle sits among the counts moves each period a little
  // (quasi-periodic), and the reference's substeps move a count's edge against the tool's path,
  // so the two are compared by what they read, not sample for sample.
  const Eq1GainFile loop;
  const auto& [set, file, lc, g, cfg] = loop;
  const double fs = lc.sample_rate_hz, T = 1.0 / fs, count = 2.0 * std::numbers::pi / 4096.0;
  for (const double held : {0.0, 5.0 * std::numbers::pi / 180.0}) {
    for (const auto& [pi, d, r] : {std::tuple{std::size_t{0}, 0.003, 4.0}, std::tuple{std::size_t{3}, 0.003, 2.5},
                                   std::tuple{std::size_t{2}, 0.005, 2.5}, std::tuple{std::size_t{1}, 0.003, 2.5}}) {
      const auto& p = set.plants[pi];
      const auto e = model::make_stick_slip(d, r);
      const auto reads = test::hunting_joint(p.tf, *e, cfg, g.joints[0].dac_bits, fs, 400.0, 0.05, held, count);
      const auto ref = analysis::measure_hunting(reads, T, "reference");
      const auto res = analysis::find_limit_cycles(*e, analysis::make_loop(lc.continuous.tf, p.tf, T), {});
      REQUIRE(res.cycles.size() == 1);
      analysis::CycleSimOptions so = as_it_runs(lc);
      so.resolver_bits = 12;
      so.reference_rad = held;
      const auto x = analysis::exact_cycle(lc.continuous, p.tf, *e, res.cycles[0], so);
      INFO(p.name << ", d " << d << ", r " << r << ", held at " << held << " rad: the reference reads " << ref.joint_amplitude_rad / count << " counts at "
                  << ref.w_rad_s << " rad/s; the tool's orbit " << x.read_amplitude_rad / count << " counts at " << x.read_w_rad_s
                  << " rad/s, repeating every " << x.period_samples << " samples; " << x.note);
      if (held == 0.0) CHECK(x.found);
      if (x.found) {
        CHECK(x.stable);
        CHECK(std::isnan(x.max_multiplier));
        CHECK(x.note.find("repeats exactly every") != std::string::npos);
        CHECK(x.w_rad_s == Approx(ref.w_rad_s).epsilon(1e-3));
      } else {  // what it settles into instead, said
        CHECK(x.quasi_periodic);
        CHECK(x.note.find("never repeats") != std::string::npos);
      }
      // An orbit reads as the reference does to 1e-3 (both to 5 digits here); a band measured
      // over 10 periods of a quasi-periodic loop, to 2 %.
      const double tol = x.found ? 1e-3 : 0.02;
      CHECK(x.read_amplitude_rad == Approx(ref.joint_amplitude_rad).epsilon(tol));
      CHECK(x.read_w_rad_s == Approx(ref.w_rad_s).epsilon(tol));
      // Without the resolver the orbit is another loop's (the smooth one, shot by Newton).
      so.resolver_bits = 0;
      const auto smooth = analysis::exact_cycle(lc.continuous, p.tf, *e, res.cycles[0], so);
      CHECK_FALSE(std::isnan(smooth.max_multiplier));
    }
  }
}

TEST_CASE("limit cycles: with the rig's noise the exact orbit is kept or left as a noisy loop written out here keeps or leaves it") {
  // Noise has no periodic orbit: the tool's orbit is the noiseless loop's, and with noise it runs
  // the loop as the rig does (the noise seeded, the resolver, the DAC) from the orbit, and says
  // whether that loop keeps it (its mean period's amplitude and its frequency within 10 %). The
  // reference: the loop under Eq. 1's gain file written out here (the runtime's ServoComp and DAC,
  // 64 substeps a sample, the element moved at each), the noise from its own generator and seed,
  // started 10 mrad off rest, measured over its last 267 s. Both directions: a cycle of several
  // mrad keeps its orbit under 0.5 mrad of noise, amplitude and frequency as the reference's; a
  // 1 mrad friction under 2 mrad of noise, and the one-count orbits of a 12-bit resolver under a
  // fifteenth of a count (their stick phase ends where the creeping error crosses the next count,
  // which the noise advances: 20 % slower cycles), are left, and the reference is off the orbit too.
  const Eq1GainFile loop;
  const auto& [set, file, lc, g, cfg] = loop;
  const double fs = lc.sample_rate_hz, T = 1.0 / fs;
  struct Case {
    std::size_t plant;
    double d, r, noise;
    int bits;
    bool keeps;
  };
  int kept = 0, left = 0;
  for (const Case& k : {Case{0, 0.003, 3.0, 0.5e-3, 0, true}, Case{1, 0.003, 3.0, 0.5e-3, 0, true},
                        Case{2, 0.003, 3.0, 0.5e-3, 0, true}, Case{3, 0.003, 1.5, 0.5e-3, 0, true},
                        Case{0, 0.003, 3.0, 0.5e-3, 12, true}, Case{3, 0.003, 3.0, 0.5e-3, 12, true},
                        Case{0, 0.001, 1.5, 2e-3, 0, false}, Case{3, 0.001, 1.5, 2e-3, 0, false},
                        Case{0, 0.003, 1.5, 0.1e-3, 12, false}, Case{2, 0.003, 1.5, 0.1e-3, 12, false}}) {
    const auto& p = set.plants[k.plant];
    const auto e = model::make_stick_slip(k.d, k.r);
    const auto res = analysis::find_limit_cycles(*e, analysis::make_loop(lc.continuous.tf, p.tf, T), {});
    REQUIRE(res.cycles.size() == 1);
    analysis::CycleSimOptions so = as_it_runs(lc);
    so.resolver_bits = k.bits;
    so.noise_rad = k.noise;
    so.seed = 7;
    const auto x = analysis::exact_cycle(lc.continuous, p.tf, *e, res.cycles[0], so);
    REQUIRE(x.found);
    REQUIRE(x.under_noise);
    const auto& u = *x.under_noise;
    // The reference's joint (or with a resolver its reading, noiseless) over its last two thirds.
    const double count = analysis::resolver_count_rad(k.bits);
    const auto ys = test::hunting_joint(p.tf, *e, cfg, g.joints[0].dac_bits, fs, 400.0, 0.01, 0.0, count, k.noise, 99);
    const auto o = analysis::detail::oscillation_of(std::vector<double>(ys.begin() + static_cast<long>(ys.size() / 3), ys.end()));
    REQUIRE(o.amplitudes.size() >= 8);
    double a_ref = 0.0;
    for (const double a : o.amplitudes) a_ref += a / static_cast<double>(o.amplitudes.size());
    const double w_ref = 2.0 * std::numbers::pi / (o.period_samples() * T);
    INFO(p.name << ", d " << k.d << ", r " << k.r << ", noise " << k.noise << ", " << k.bits << " bits: the orbit "
                << x.joint_amplitude_rad << " rad at " << x.w_rad_s << " rad/s; " << u.note << "; the reference " << a_ref
                << " rad at " << w_ref << " rad/s");
    CHECK(u.noise_rad == k.noise);
    CHECK(u.keeps == k.keeps);
    CHECK_THAT(u.note, Catch::Contains(k.keeps ? "keeps it" : "leaves it"));
    // The reference is off the orbit where the tool says the noisy loop leaves it.
    const bool ref_keeps = std::abs(w_ref / x.w_rad_s - 1.0) <= 0.1 &&
                           (k.bits > 0 || std::abs(a_ref / x.joint_amplitude_rad - 1.0) <= 0.1);
    CHECK(ref_keeps == k.keeps);
    if (u.w_rad_s > 0.0) {
      // Where the noisy loop has a cycle, it is the reference's.
      CHECK(u.w_rad_s == Approx(w_ref).epsilon(0.015));
      if (k.bits == 0 && k.keeps) CHECK(u.joint_amplitude_rad == Approx(a_ref).epsilon(0.01));
    }
    (k.keeps ? kept : left) += 1;
  }
  CHECK(kept == 6);
  CHECK(left == 4);
  // An unstable orbit is left under any noise: the conditionally stable loop's cycle (the edge
  // between rest and growth of the test above).
  const auto comp = io::parse_compensator("[compensator]\ngain = 0.7\nzeros_rad_s = [1.0, 1.0]\npoles_rad_s = [20.0, 20.0]\n",
                                          "lead.toml");
  const lti::TransferFunction plant(lti::Polynomial{1.0}, lti::Polynomial{1.0, 0.0, 0.0, 0.0});
  const auto pwl = model::make_piecewise_linear({{1.0, 1.0}, {2.0, 1.8}});
  const auto res = analysis::find_limit_cycles(*pwl, analysis::make_loop(comp.tf, plant, 0.01), {});
  REQUIRE(res.cycles.size() == 1);
  analysis::CycleSimOptions so;
  so.sample_rate_hz = 100.0;
  so.noise_rad = 1e-3;
  const auto x = analysis::exact_cycle(comp, plant, *pwl, res.cycles[0], so);
  REQUIRE(x.found);
  CHECK_FALSE(x.stable);
  REQUIRE(x.under_noise);
  INFO(x.under_noise->note);
  CHECK_FALSE(x.under_noise->keeps);
  // Without noise, nothing is said of it.
  so.noise_rad = 0.0;
  CHECK_FALSE(analysis::exact_cycle(comp, plant, *pwl, res.cycles[0], so).under_noise);
}

TEST_CASE("limit cycles: with a gain file the simulated cycle is the servo's, anti-windup and all") {
  // The gain file clears the integral whenever the error changes sign (factor 0): in a hunting
  // cycle that is twice a period. The reference: the runtime's own ServoComp and DAC rounding
  // (runtime::dac_output) in a loop written here, the plant in 64 exact substeps a sample and the
  // element moved at each (no path model), started 4 mrad off rest; its settled cycle against
  // simulate_cycle's with the gain file's rules.
  // Also off the file's case: the forward-Euler integral and a halving at each sign change.
  const auto set = table1();
  const std::string original = test::data_path("../tests/apps/nichols/inputs/eq1_matched_gains.toml");
  std::ifstream in(original);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto replace = [&](const std::string& from, const std::string& to) {
    const auto at = text.find(from);
    REQUIRE(at != std::string::npos);
    text.replace(at, from.size(), to);
  };
  replace("integral_rule = \"trapezoidal\"", "integral_rule = \"forward_euler\"");
  replace("integral_sign_change_factor = 0", "integral_sign_change_factor = 0.5");
  const std::string variant =
      (std::filesystem::temp_directory_path() / ("loopsmith_euler_half_" + std::to_string(::getpid()) + ".toml")).string();
  std::ofstream(variant) << text;
  for (const auto& [file, pi, factor] : {std::tuple{original, std::size_t{0}, 0.0}, std::tuple{original, std::size_t{2}, 0.0},
                                         std::tuple{variant, std::size_t{0}, 0.5}}) {
    const auto lc = io::read_loop_compensator(file, "");
    REQUIRE(lc.servo);
    CHECK(lc.servo->integral_sign_change_factor == factor);
    const auto g = io::read_gain_file(file);
    const auto cfg = model::servo_config(g.joints[0]);
    const double fs = lc.sample_rate_hz, T = 1.0 / fs;
    const auto& p = set.plants[pi];
    const auto e = model::make_stick_slip(0.001, 3.0);
    // The reference loop.
    const std::vector<double> ys = test::hunting_joint(p.tf, *e, cfg, g.joints[0].dac_bits, fs, 400.0, 0.004);
    // Its last 100 s: the mean period from upward crossings of the middle, and the amplitude.
    const std::vector<double> tail(ys.end() - static_cast<long>(100.0 * fs), ys.end());
    const auto [lo, hi] = std::minmax_element(tail.begin(), tail.end());
    const double mid = 0.5 * (*lo + *hi);
    std::vector<double> ups;
    for (std::size_t k = 1; k < tail.size(); ++k)
      if (tail[k - 1] < mid && tail[k] >= mid) ups.push_back(static_cast<double>(k));
    REQUIRE(ups.size() >= 5);
    const double w_ref = 2.0 * std::numbers::pi / ((ups.back() - ups.front()) / static_cast<double>(ups.size() - 1) * T);
    const double ay_ref = 0.5 * (*hi - *lo);
    // The tool's loop, with and without the servo's rules.
    const auto res = analysis::find_limit_cycles(*e, analysis::make_loop(lc.continuous.tf, p.tf, T), {});
    REQUIRE(res.cycles.size() == 1);
    analysis::CycleSimOptions so = as_it_runs(lc);
    const auto with = analysis::simulate_cycle(lc.continuous, p.tf, *e, res.cycles[0], so);
    so.servo->dac_bits = 0;
    const auto unrounded = analysis::simulate_cycle(lc.continuous, p.tf, *e, res.cycles[0], so);
    so.servo.reset();
    const auto without = analysis::simulate_cycle(lc.continuous, p.tf, *e, res.cycles[0], so);
    INFO(p.name << ": reference " << ay_ref << " rad at " << w_ref << " rad/s; with the rules " << with.joint_amplitude_rad
                << " at " << with.w_rad_s << "; without " << without.joint_amplitude_rad << " at " << without.w_rad_s);
    REQUIRE(with.found);
    CHECK(with.w_rad_s == Approx(w_ref).epsilon(0.005));
    // The DAC's whole counts move the cycle by about 1 % (a command of some 10 counts): without
    // them the simulation is several times further off.
    CHECK(std::abs(with.w_rad_s - w_ref) < 0.3 * std::abs(unrounded.w_rad_s - w_ref));
    CHECK(with.joint_amplitude_rad == Approx(ay_ref).epsilon(0.02));
    // The free integral's cycle is another loop's (3 to 4 % slower with the integral cleared, 1 %
    // halved), which the rules' one is not.
    if (factor == 0.0) CHECK(std::abs(without.w_rad_s / w_ref - 1.0) > 0.025);
    CHECK(std::abs(with.w_rad_s - w_ref) < 0.1 * std::abs(without.w_rad_s - w_ref));
  }
  std::filesystem::remove(variant);
}

TEST_CASE("limit cycles: an exact orbit far from the cycle it refines is not reported as found") {
  // Once reported as found: a relay of 1 rad, an orbit of 2,336,919 rad (the describing function
  // 0.073, the simulation 0.0727); ratio 1e6, an orbit of 2.8e-14 rad (530 rad simulated).
  const auto set = table1();
  const auto c = eq1();
  const double T = 1.0 / 120.0;
  analysis::CycleSimOptions so;
  so.sample_rate_hz = 120.0;
  const auto& p = set.plants[0];
  const auto L = analysis::make_loop(c.tf, p.tf, T);
  for (const auto& e : {model::make_relay(1.0), model::make_stick_slip(0.001, 1e6)}) {
    const auto res = analysis::find_limit_cycles(*e, L, {});
    REQUIRE_FALSE(res.cycles.empty());
    const auto& df = res.cycles[0];
    const auto sim = analysis::simulate_cycle(c, p.tf, *e, df, so);
    const auto ex = analysis::exact_cycle(c, p.tf, *e, df, so);
    INFO(e->name() << ": DF " << df.amplitude_rad << ", sim " << sim.amplitude_rad << ", exact " << ex.amplitude_rad
                   << " (" << ex.note << ")");
    if (ex.found) {
      CHECK(ex.amplitude_rad < 5.0 * df.amplitude_rad);
      CHECK(ex.amplitude_rad > df.amplitude_rad / 5.0);
      CHECK(ex.amplitude_rad < 5.0 * sim.amplitude_rad);
      CHECK(ex.amplitude_rad > sim.amplitude_rad / 5.0);
    } else {
      CHECK_FALSE(ex.note.empty());
    }
  }
}

TEST_CASE("limit cycles: with backlash the true cycle is smaller and a third slower than predicted") {
  const auto set = table1();
  const auto c = eq1();
  const auto L = analysis::make_loop(c.tf, set.plants[0].tf, 1.0 / 120.0);
  const auto e = model::make_backlash(0.001);
  const auto df = analysis::find_limit_cycles(*e, L, {}).cycles.at(0);
  const auto sim = analysis::simulate_cycle(c, set.plants[0].tf, *e, df, {});
  REQUIRE(sim.found);
  CHECK(sim.amplitude_rad == Approx(0.935 * df.amplitude_rad).epsilon(0.02));  // 6.5 % smaller
  CHECK(sim.w_rad_s == Approx(0.65 * df.w_rad_s).epsilon(0.05));              // 35 % lower
}

TEST_CASE("limit cycles: a relay's output is a level, not the joint: no joint amplitude is reported") {
  // The issue: a relay's "joint amplitude" was reported as if the relay were a friction case.
  const auto set = table1();
  const std::vector<model::Plant> one{set.plants[0]};
  const auto relay = analysis::analyze_limit_cycles(one, eq1(), {{std::shared_ptr<const model::Nonlinearity>(model::make_relay(1e-3)), 0.0}}, {});
  REQUIRE(relay.cases.size() == 1);
  CHECK_FALSE(relay.cases[0].joint_output);
  const auto stick = analysis::analyze_limit_cycles(one, eq1(), analysis::stick_slip_family(1e-3, {1.0, 2.0}), {});
  for (const auto& c : stick.cases) CHECK(c.joint_output);
  const auto table = report::limit_cycle_table(relay.cases, false, false);
  const auto json = report::limit_cycle_json(relay.cases, 0.0);
  INFO(table);
  CHECK(json.find("\"joint_amplitude_rad\": null, \"joint_amplitude_counts\": null") != std::string::npos);
  // The relay's cycle itself by hand: N(A) = 4M/(pi A) real, so w is the phase crossover and
  // A = 4 M |L(w_pc)| / pi.
  REQUIRE(relay.cases[0].result.cycles.size() == 1);
  const auto& y = relay.cases[0].result.cycles[0];
  const std::complex<double> L = eq1().tf.at(y.w_rad_s) * set.plants[0].tf.at(y.w_rad_s);
  CHECK(std::abs(std::arg(L)) == Approx(std::numbers::pi).epsilon(1e-9));
  CHECK(y.amplitude_rad == Approx(4e-3 * std::abs(L) / std::numbers::pi).epsilon(1e-9));
}

TEST_CASE("limit cycles: the simulated loop reads the joint through the rig's resolver and noise") {
  // Eq. 1 on plant 1 with stick-slip, r = 3, at 120 Hz. A 24-bit resolver (0.37 urad) leaves the
  // cycle as it is to within its own sensitivity (a perturbation of a few counts of 24 bits moves a
  // slip by a sample: the settled amplitude by 0.6 %, measured; 2 % allowed); a 12-bit one (1.534
  // mrad a count) moves a cycle of several counts (d = 10 mrad:
  // the joint's ~10 mrad) by about a count at most, and says nothing of it; a cycle under one count
  // (d = 1 mrad: the joint's ~1.1 mrad) is reported with the note that the quantizer dominates it.
  // Noise is seeded: the same seed, the same cycle.
  const auto set = table1();
  const auto c = eq1();
  const auto& p = set.plants[0];
  const auto L = analysis::make_loop(c.tf, p.tf, 1.0 / 120.0);
  const double count = 2.0 * std::numbers::pi / 4096.0;
  for (const double d : {0.01, 0.001}) {
    const auto e = model::make_stick_slip(d, 3.0);
    const auto df = analysis::find_limit_cycles(*e, L, {}).cycles.at(0);
    analysis::CycleSimOptions smooth, fine, rig;
    fine.resolver_bits = 24;
    rig.resolver_bits = 12;
    rig.noise_rad = 1e-4;
    rig.seed = 9;
    const auto a = analysis::simulate_cycle(c, p.tf, *e, df, smooth);
    const auto b = analysis::simulate_cycle(c, p.tf, *e, df, fine);
    const auto q = analysis::simulate_cycle(c, p.tf, *e, df, rig);
    const auto q2 = analysis::simulate_cycle(c, p.tf, *e, df, rig);
    REQUIRE(a.found);
    REQUIRE(b.found);
    REQUIRE(q.found);
    INFO("d = " << d << ": joint " << a.joint_amplitude_rad << ", 24 bits " << b.joint_amplitude_rad << ", 12 bits + noise "
                << q.joint_amplitude_rad);
    CHECK(std::abs(b.joint_amplitude_rad - a.joint_amplitude_rad) < 0.02 * a.joint_amplitude_rad);
    CHECK(q.joint_amplitude_rad == q2.joint_amplitude_rad);
    CHECK(b.note.empty());
    if (d == 0.01) {
      CHECK(a.joint_amplitude_rad > 4.0 * count);
      CHECK(std::abs(q.joint_amplitude_rad - a.joint_amplitude_rad) < 1.5 * count);
      CHECK(q.note.empty());
    } else {
      CHECK(q.joint_amplitude_rad < count);
      CHECK_THAT(q.note, Catch::Contains("under one resolver count") && Catch::Contains("the quantizer dominates"));
    }
  }
  analysis::CycleSimOptions bad;
  bad.resolver_bits = 1;
  const auto e = model::make_stick_slip(0.001, 3.0);
  const auto df = analysis::find_limit_cycles(*e, L, {}).cycles.at(0);
  CHECK_THROWS_WITH(analysis::simulate_cycle(c, p.tf, *e, df, bad), Catch::Contains("2 to 24"));
  bad.resolver_bits = 0;
  bad.noise_rad = -1.0;
  CHECK_THROWS_WITH(analysis::simulate_cycle(c, p.tf, *e, df, bad), Catch::Contains("noise_rad"));
}
