#include "loopsmith/runtime/trajectory.hpp"

#include <catch2/catch.hpp>

using loopsmith::runtime::Trajectory;

TEST_CASE("trajectories: step, ramp, triangle, sine and a table") {
  Trajectory s;
  s.amplitude_rad = 0.1;
  CHECK(s.at(0.0) == 0.1);
  CHECK(s.at(5.0) == 0.1);
  Trajectory r;
  r.kind = Trajectory::Kind::kRamp;
  r.rate_rad_s = 0.02;
  CHECK(r.at(2.5) == Approx(0.05));
  Trajectory t;
  t.kind = Trajectory::Kind::kTriangle;
  t.amplitude_rad = 0.026;  // the paper's 1.5 deg triangle at 0.1 Hz
  t.frequency_hz = 0.1;
  CHECK(t.at(0.0) == Approx(0.0).margin(1e-15));
  CHECK(t.at(2.5) == Approx(0.026));   // a quarter period
  CHECK(t.at(5.0) == Approx(0.0).margin(1e-15));
  CHECK(t.at(7.5) == Approx(-0.026));
  CHECK(t.at(1.25) == Approx(0.013));  // linear in between
  CHECK(t.at(12.5) == Approx(0.026));  // periodic
  Trajectory w;
  w.kind = Trajectory::Kind::kSine;
  w.amplitude_rad = 0.01;
  w.frequency_hz = 0.5;
  CHECK(w.at(0.5) == Approx(0.01));
  CHECK(w.at(1.0) == Approx(0.0).margin(1e-15));
  Trajectory c;
  c.kind = Trajectory::Kind::kTable;
  c.t = {0.0, 1.0, 3.0};
  c.r = {0.0, 0.1, -0.1};
  CHECK(c.at(-1.0) == 0.0);
  CHECK(c.at(0.5) == Approx(0.05));
  CHECK(c.at(2.0) == Approx(0.0).margin(1e-15));
  CHECK(c.at(9.0) == -0.1);
  Trajectory late;
  late.amplitude_rad = 1.0;
  late.start_s = 2.0;
  CHECK(late.at(1.0) == 0.0);
  CHECK(late.at(2.0) == 1.0);
}
