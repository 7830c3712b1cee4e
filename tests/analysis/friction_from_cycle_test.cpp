#include "loopsmith/analysis/friction_from_cycle.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "loopsmith/error.hpp"
#include "loopsmith/io/compensator_file.hpp"
#include "loopsmith/io/gain_file.hpp"
#include "loopsmith/io/plant_set.hpp"
#include "loopsmith/model/gains.hpp"
#include "servo_loop_reference.hpp"
#include "test_util.hpp"

using namespace loopsmith;

namespace {

// The elbow's loop as Eq. 1's gain file runs it: the Table 1 plants, the file's compensator and
// servo rules, and the joint hunting under the runtime's ServoComp in the tests' own loop.
struct Eq1Loop {
  model::PlantSet set = io::read_plant_set(test::data_path("titan2/elbow_plants.toml"));
  std::string file = test::data_path("../tests/apps/nichols/inputs/eq1_matched_gains.toml");
  io::LoopCompensator lc = io::read_loop_compensator(file, "");
  model::GainFile g = io::read_gain_file(file);
  double fs = lc.sample_rate_hz;
  analysis::CycleSimOptions options() const {
    analysis::CycleSimOptions so;
    so.sample_rate_hz = fs;
    so.discrete = lc.discrete;
    so.servo = lc.servo;
    return so;
  }
  std::vector<double> hunting(std::size_t plant, double d, double r, double seconds, double start_rad,
                              double reference_rad = 0.0, double count_rad = 0.0) const {
    return test::hunting_joint(set.plants[plant].tf, *model::make_stick_slip(d, r), model::servo_config(g.joints[0]),
                               g.joints[0].dac_bits, fs, seconds, start_rad, reference_rad, count_rad);
  }
};

}  // namespace

TEST_CASE("friction from a cycle: a sine's amplitude and frequency, by hand") {
  // 3 mrad at 2.5 rad/s after a decaying start, at 120 Hz: the second half's periods.
  std::vector<double> y;
  for (int k = 0; k < 120 * 60; ++k) {
    const double t = k / 120.0;
    y.push_back(0.003 * std::sin(2.5 * t) + 0.01 * std::exp(-t) + 1e-3);
  }
  const auto c = analysis::measure_hunting(y, 1.0 / 120.0, "sine");
  CHECK(c.periods >= 10);
  CHECK(c.joint_amplitude_rad == Approx(0.003).epsilon(1e-3));
  CHECK(c.w_rad_s == Approx(2.5).epsilon(1e-3));
  CHECK(c.amplitude_spread < 1e-3);
  // An oscillation dying out (coming to rest: no hunting cycle) is refused, a joint at rest, and
  // too few periods.
  std::vector<double> dying;
  for (int k = 0; k < 120 * 60; ++k) dying.push_back(0.003 * std::exp(-k / (120.0 * 40.0)) * std::sin(2.5 * k / 120.0));
  CHECK_THROWS_WITH(analysis::measure_hunting(dying, 1.0 / 120.0, "dying"), Catch::Contains("not settled"));
  CHECK_THROWS_AS(analysis::measure_hunting(std::vector<double>(1000, 0.2), 1.0 / 120.0, "rest"), InputError);
  y.resize(120 * 4);
  CHECK_THROWS_AS(analysis::measure_hunting(y, 1.0 / 120.0, "short"), InputError);
}

TEST_CASE("friction from a cycle: d and r recovered from the hunting of a servo written out here") {
  // The joint hunts under Eq. 1's gain file (the runtime's ServoComp, its anti-windup and DAC
  // rounding) with known friction, in a loop of the test's own (64 substeps a sample, the element
  // moved at each): from its last 200 s, friction_from_cycle finds d and r that make the tool's
  // loop settle into that cycle. The bound is 10 %.
  const Eq1Loop loop;
  const auto so = loop.options();
  for (const auto& [pi, d, r] : {std::tuple{std::size_t{0}, 0.001, 3.0}, std::tuple{std::size_t{2}, 0.002, 1.5},
                                 std::tuple{std::size_t{3}, 0.001, 5.0}}) {
    const auto& p = loop.set.plants[pi];
    const auto m = analysis::measure_hunting(loop.hunting(pi, d, r, 400.0, 4.0 * d), 1.0 / loop.fs, "hunting");
    const auto f = analysis::friction_from_cycle(loop.lc.continuous, p.tf, m, so);
    INFO(p.name << ", d " << d << ", r " << r << ": measured " << m.joint_amplitude_rad << " rad at " << m.w_rad_s
                << " rad/s; found d " << f.coulomb_deflection_rad << ", r " << f.stiction_ratio);
    CHECK(f.coulomb_deflection_rad == Approx(d).epsilon(0.10));
    CHECK(f.stiction_ratio == Approx(r).epsilon(0.10));
    CHECK(f.cycle.w_rad_s == Approx(m.w_rad_s).epsilon(0.003));
    CHECK(f.cycle.joint_amplitude_rad == Approx(m.joint_amplitude_rad).epsilon(0.003));
  }
}

TEST_CASE("friction from a cycle: a frequency no stick-slip gives the loop is refused, with the range") {
  const Eq1Loop loop;
  analysis::HuntingCycle m;
  m.joint_amplitude_rad = 0.002;
  m.w_rad_s = 40.0;  // near the plant's resonance: no friction cycle is that fast
  CHECK_THROWS_WITH(analysis::friction_from_cycle(loop.lc.continuous, loop.set.plants[0].tf, m, loop.options()),
                    Catch::Contains("outside what stick-slip friction gives this loop"));
}

TEST_CASE("friction from a cycle: read through a resolver, the region the log tells holds the friction") {
  // The joint hunts under Eq. 1's gain file at 5 deg (the runtime's ServoComp in the test's own
  // loop, 64 substeps a sample), read in whole counts of a 12-bit resolver as a rig's log reads
  // it. The loop's cycle moves by steps with the friction there, so the solve gives a region:
  // it must hold the friction the joint has, and the estimate's loop must read the log's cycle
  // (a quarter of a count, 2 % in frequency). Solved on the joint's amplitude instead (the last
  // version), 7 of 20 such logs of 1.9 to 5 counts were found at all.
  const Eq1Loop loop;
  const double count = 2.0 * std::numbers::pi / 4096.0, held = 5.0 * std::numbers::pi / 180.0;
  auto so = loop.options();
  so.resolver_bits = 12;
  so.reference_rad = held;
  for (const auto& [pi, d, r] : {std::tuple{std::size_t{0}, 0.005, 4.0}, std::tuple{std::size_t{2}, 0.003, 4.0},
                                 std::tuple{std::size_t{3}, 0.005, 2.5}}) {
    const auto& p = loop.set.plants[pi];
    const auto m = analysis::measure_hunting(loop.hunting(pi, d, r, 300.0, 4.0 * d, held, count), 1.0 / loop.fs, "hunting");
    const auto f = analysis::friction_from_cycle(loop.lc.continuous, p.tf, m, so);
    REQUIRE(f.region);
    const auto& region = *f.region;
    INFO(p.name << ", d " << d << ", r " << r << ": the log's " << m.joint_amplitude_rad / count << " counts at " << m.w_rad_s
                << " rad/s; d " << region.coulomb_low_rad << " to " << region.coulomb_high_rad << ", r " << region.ratio_low
                << " to " << region.ratio_high << ", estimate " << f.coulomb_deflection_rad << ", " << f.stiction_ratio);
    CHECK(m.joint_amplitude_rad > 2.5 * count);  // (the cases are cycles of several counts)
    CHECK(region.coulomb_low_rad <= d);
    CHECK(d <= region.coulomb_high_rad);
    CHECK(region.ratio_low <= r);
    CHECK(r <= region.ratio_high);
    CHECK(region.coulomb_high_rad < 1.6 * region.coulomb_low_rad);  // a region that says something
    CHECK(region.ratio_high < 1.8 * region.ratio_low);
    CHECK(std::abs(f.cycle.read_amplitude_rad - m.joint_amplitude_rad) <= 0.25 * count);
    CHECK(f.cycle.read_w_rad_s == Approx(m.w_rad_s).epsilon(0.02));
    CHECK(region.coulomb_low_rad <= f.coulomb_deflection_rad);
    CHECK(f.coulomb_deflection_rad <= region.coulomb_high_rad);
  }
  // A joint toggling between two neighbouring counts: its amplitude is not in the log.
  const auto m = analysis::measure_hunting(loop.hunting(1, 0.003, 1.5, 300.0, 0.012, held, count), 1.0 / loop.fs, "hunting");
  CHECK(m.joint_amplitude_rad == Approx(count).epsilon(1e-9));
  CHECK_THROWS_WITH(analysis::friction_from_cycle(loop.lc.continuous, loop.set.plants[1].tf, m, so),
                    Catch::Contains("under 1.5 resolver counts") && Catch::Contains("the quantizer dominates"));
}

TEST_CASE("friction from a cycle: a plant set's friction against the log's") {
  analysis::FrictionFromCycle found;
  found.coulomb_deflection_rad = 0.002;
  found.stiction_ratio = 3.0;
  const auto with = [](double d, double r) {
    model::PlantFriction p;
    p.coulomb_deflection_rad = d;
    p.stiction_ratio = r;
    return p;
  };
  // Without a resolver: d and r each within 10 % (by hand: +9.5 % and -8.3 %; +10.5 %; -10.7 %).
  CHECK(analysis::compare_friction(found, with(0.00219, 2.75)).agrees);
  CHECK_FALSE(analysis::compare_friction(found, with(0.00221, 3.0)).agrees);
  CHECK_FALSE(analysis::compare_friction(found, with(0.002, 2.68)).agrees);
  CHECK_THAT(analysis::compare_friction(found, with(0.00221, 3.0)).verdict, Catch::Contains("d +10.5 %") && Catch::Contains("NOT within 10 %"));
  // Through a resolver: inside the region, whatever the estimate.
  found.region = analysis::FrictionFromCycle::Region{0.0018, 0.0025, 2.5, 3.5, 5, 0.0015};
  CHECK(analysis::compare_friction(found, with(0.0024, 3.4)).agrees);  // 20 % and 13 % off the estimate
  CHECK_FALSE(analysis::compare_friction(found, with(0.0026, 3.0)).agrees);
  CHECK_FALSE(analysis::compare_friction(found, with(0.002, 3.6)).agrees);
  CHECK_THAT(analysis::compare_friction(found, with(0.0026, 3.0)).verdict, Catch::Contains("NOT inside the region"));
}

TEST_CASE("friction from a cycle: a cycle under one resolver count is the quantizer's") {
  // Read through a 12-bit resolver (1.53 mrad a count), a 1 mrad cycle says nothing of friction.
  const Eq1Loop loop;
  auto so = loop.options();
  so.resolver_bits = 12;
  analysis::HuntingCycle m;
  m.joint_amplitude_rad = 0.001;
  m.w_rad_s = 1.3;
  CHECK_THROWS_WITH(analysis::friction_from_cycle(loop.lc.continuous, loop.set.plants[0].tf, m, so),
                    Catch::Contains("under 1.5 resolver counts") && Catch::Contains("the quantizer dominates"));
}

TEST_CASE("hunting check: a loop of one to two counts is predicted at the log's reference") {
  // Under a few resolver counts where the cycle sits among the counts sets which cycle the loop
  // hunts in. The reference: the runtime's ServoComp holding 5 deg (56.89 counts of a 12-bit
  // resolver) and reading the joint in whole counts from 0, in the test's own loop (the joint in
  // its own coordinates, 64 substeps a sample, the element moved at each). The tool's prediction,
  // its loop held at the log's reference, must match each settled log's cycle within the check's
  // 10 % (held about 0, 5 of 9 such logs of servo-run's simulated rig were missed by 6 to 14 %).
  const Eq1Loop loop;
  const auto& lc = loop.lc;
  const double count = 2.0 * std::numbers::pi / 4096.0, held = 5.0 * std::numbers::pi / 180.0;
  analysis::LimitCycleAnalysisOptions ao;
  ao.sample_rate_hz = loop.fs;
  ao.discrete = lc.discrete;
  ao.servo = lc.servo;
  ao.simulate = true;
  ao.resolver_bits = 12;
  int checked = 0;
  for (const auto& [pi, d, r] : {std::tuple{std::size_t{0}, 0.0025, 2.5}, std::tuple{std::size_t{1}, 0.002, 3.0},
                                 std::tuple{std::size_t{3}, 0.003, 2.5}, std::tuple{std::size_t{0}, 0.003, 2.0},
                                 std::tuple{std::size_t{3}, 0.002, 3.0}, std::tuple{std::size_t{2}, 0.002, 2.5}}) {
    const auto& p = loop.set.plants[pi];
    const auto ys = loop.hunting(pi, d, r, 150.0, 0.04, held, count);
    analysis::HuntingCycle m;
    try {
      m = analysis::measure_hunting(ys, 1.0 / loop.fs, "hunting");
    } catch (const InputError&) {  // a loop changing between cycles a count apart: not a log to check
      continue;                     // (2 of these 6: plant 1 at 2.5 mrad, plant 4 at 2 mrad)
    }
    INFO(p.name << ", d " << d << ", r " << r << ": the log's cycle " << m.joint_amplitude_rad / count << " counts at "
                << m.w_rad_s << " rad/s");
    CHECK(m.joint_amplitude_rad < 2.0 * count);  // the cases are the band this is about
    ao.reference_rad = held;
    const auto a = analysis::analyze_limit_cycles({p}, lc.continuous, analysis::stick_slip_family(d, {r}), ao);
    const auto h = analysis::check_hunting(a.cases.front(), m, count, true);
    INFO(h.verdict);
    CHECK_FALSE(h.quantizer_dominates);
    CHECK(h.passed);
    // Whole counts further on, the loop is the same: so is the prediction.
    ao.reference_rad = held + 7.0 * count;
    const auto moved = analysis::analyze_limit_cycles({p}, lc.continuous, analysis::stick_slip_family(d, {r}), ao);
    const auto hm = analysis::check_hunting(moved.cases.front(), m, count, true);
    REQUIRE(hm.predicted);
    CHECK(hm.predicted->read_amplitude_rad == Approx(h.predicted->read_amplitude_rad).epsilon(1e-9));
    CHECK(hm.predicted->read_w_rad_s == Approx(h.predicted->read_w_rad_s).epsilon(1e-9));
    // Without the log's reference the check does not go under two counts.
    CHECK(analysis::check_hunting(a.cases.front(), m, count, false).quantizer_dominates);
    ++checked;
  }
  CHECK(checked >= 4);
}

TEST_CASE("hunting check: the reference a hunting log holds") {
  std::vector<double> r(200, 0.0);
  for (std::size_t k = 100; k < r.size(); ++k) r[k] = 0.0872664626;  // a step, then held over the second half
  CHECK(analysis::held_reference(r, "log") == 0.0872664626);
  r[150] = 0.0873;  // moved inside the measured half
  CHECK_THROWS_WITH(analysis::held_reference(r, "log"), Catch::Contains("the reference r moves over the log's second half"));
  CHECK_THROWS_AS(analysis::held_reference({}, "log"), InputError);
}
