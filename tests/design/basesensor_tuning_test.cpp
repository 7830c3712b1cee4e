// The acceptance on the bundled Titan II simulation (15 % stiction, 10 % Coulomb of
// capacity): P + base sensor tuned by tune_base_sensor against the PI of the paper's 75 % rule
// and against the searched PI. One tuning run (about 17 s) serves the sections of the case; the cases are
// named "acceptance" so that the sanitizer pass, where it would take minutes, leaves them out
// (scripts/test.sh); the library code they run is covered there by the sim and golden tests.
//
// The figures (recipes/basesensor-tables.sh): P + base sensor 73-77 % below the rule's PI on
// the triangles and the sine, 66 % with the payload, 70 % on the circle, and below the searched
// PI on every task (by 4 % on the circle, where both are limited by the joints' slips).
#include <catch2/catch.hpp>

#include "loopsmith/design/basesensor_tuning.hpp"

using namespace loopsmith;

namespace {
const design::BaseSensorTuningResult& tuned() {
  static const design::BaseSensorTuningResult r = design::tune_base_sensor(sim::FineMotionSetup{});
  return r;
}
const design::TaskComparison& task(const std::string& name) {
  for (const auto& t : tuned().tasks)
    if (t.name == name) return t;
  FAIL("no task " << name);
  return tuned().tasks.front();
}
}  // namespace

TEST_CASE("acceptance: the 75 % rule finds the P loop's oscillation near its linear limit", "[design][acceptance]") {
  design::BaseSensorTuningResult r;
  r.pi_rule = design::pi_75_rule(sim::FineMotionSetup{});
  REQUIRE(r.pi_rule.found);
  // Routh limit of the P loop on the plant, b / (a K); the 7 ms hold lowers it, the friction's
  // damping of small motions raises it: the onset found in simulation lies within 0.8..1.5 of it.
  const sim::FineMotionSetup s;
  const double routh = s.arm.plant.den()[2] / (s.arm.plant.den()[3] * s.arm.plant.num()[0]);
  CHECK(r.pi_rule.critical.k_p > 0.8 * routh);
  CHECK(r.pi_rule.critical.k_p < 1.5 * routh);
  CHECK(r.pi_rule.gains.k_p == Approx(0.75 * r.pi_rule.critical.k_p));
  CHECK(r.pi_rule.gains.k_i == Approx(0.75 * r.pi_rule.critical.k_i));
  // 75 % of the level keeps the joint at rest; the level itself does not.
  CHECK(sim::rest_motion(s, r.pi_rule.gains).moving_fraction <= 0.5);
  CHECK(sim::rest_motion(s, r.pi_rule.critical).moving_fraction > 0.5);
}

TEST_CASE("acceptance: P + base sensor against PI on the bundled Titan II", "[design][acceptance]") {
  // One tuning run (the static above) for the three sections.
  const auto& r = tuned();
  REQUIRE(r.tasks.size() == 5);
  SECTION("lower than the 75 %-rule PI on every task, by 30 % on the triangles, the sine and the circle") {
    CHECK(r.rest_ok);
    CHECK(r.rest_moving_fraction <= 0.5);
    for (const auto& t : r.tasks) {
      INFO(t.name << ": PI " << t.pi.rms << ", P + base sensor " << t.bs.rms);
      CHECK(t.bs.rms < t.pi.rms);
      CHECK(t.improvement == Approx(1.0 - t.bs.rms / t.pi.rms));
    }
    for (const char* name : {"triangle 1.5 deg", "triangle 0.5 deg", "sine 1 deg", "circle 15 mm"}) {
      INFO(name);
      CHECK(task(name).improvement >= 0.30);
    }
    // The same gains, run again, give the same figures (reproducible).
    const auto again = sim::run_task(sim::FineMotionSetup{}, sim::paper_tasks()[0], r.gains);
    CHECK(again.rms == task("triangle 1.5 deg").bs.rms);
  }
  SECTION("at least 50 % lower with the payload") {
    const auto& t = task("sine 1 deg, 210 N payload");
    INFO("improvement " << t.improvement);
    CHECK(t.improvement >= 0.50);
  }
  SECTION("no worse than the searched PI on any task") {
    for (const auto& t : r.tasks) {
      INFO(t.name << ": searched PI " << t.pi_searched.rms << ", P + base sensor " << t.bs.rms);
      CHECK(t.bs.rms <= t.pi_searched.rms);
    }
  }
}
