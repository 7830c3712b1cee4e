// Base-sensor gain files: written and read back, and bad ones refused with the line and rule.
#include <catch2/catch.hpp>

#include "loopsmith/error.hpp"
#include "loopsmith/io/basesensor_gains.hpp"
#include "loopsmith/sim/fine_motion.hpp"

using namespace loopsmith;

TEST_CASE("base-sensor gains: round trip", "[io][basesensor]") {
  model::BaseSensorGainFile g;
  g.tuning = {188.36512, 94.406, 0.0273};
  g.joints = sim::joint_gains(sim::FineMotionSetup{}, g.tuning);
  g.joints.integral_limit_counts = 1500.0;
  const auto back = io::parse_basesensor_gains(io::format_basesensor_gains(g), "mem");
  CHECK(back.sample_time_s == 0.007);
  CHECK(back.tuning.K_p == g.tuning.K_p);
  CHECK(back.tuning.K_int == g.tuning.K_int);
  CHECK(back.joints.integral_limit_counts == 1500.0);
  for (std::size_t i = 0; i < 3; ++i) {
    CHECK(back.joints.K_p[i] == g.joints.K_p[i]);
    CHECK(back.joints.K_ff[i] == g.joints.K_ff[i]);
    CHECK(back.joints.K_int[i] == g.joints.K_int[i]);
  }
  // The bundled file reads.
  const auto bundled = io::read_basesensor_gains(LOOPSMITH_DATA_DIR "/titan2/basesensor-gains.toml");
  CHECK(bundled.tuning.K_p > 0.0);
}

TEST_CASE("base-sensor gains: bad files name the line and the rule", "[io][basesensor]") {
  model::BaseSensorGainFile g;
  g.tuning = {188.0, 94.0, 0.03};
  g.joints = sim::joint_gains(sim::FineMotionSetup{}, g.tuning);
  const std::string good = io::format_basesensor_gains(g);
  const auto fails = [](const std::string& text, const std::string& what) {
    try {
      io::parse_basesensor_gains(text, "g.toml");
    } catch (const InputError& e) {
      INFO(e.what());
      CHECK(std::string(e.what()).find(what) != std::string::npos);
      return;
    }
    FAIL("accepted: " << text);
  };
  fails("format = \"loopsmith-gains\"\nversion = 1\n", "not a base-sensor gain file");
  std::string bad = good;
  bad.replace(bad.find("K_ff = 94"), 9, "K_ff = -94");
  fails(bad, "K_ff = -94 must be positive");
  bad = good;
  bad.replace(bad.find("version = 1"), 11, "version = 2");
  fails(bad, "version 2 is not 1");
  bad = good.substr(0, good.rfind("[[joint]]"));
  fails(bad, "three [[joint]] tables");
  bad = good;
  bad.replace(bad.find("sample_time_s = 0.007"), 21, "sample_time_s = 0");
  fails(bad, ":5: sample_time_s = 0 must be in (0, 1] s");
  // Unknown keys, in every table: a key not read is a setting not applied.
  bad = good;
  bad.replace(bad.find("output_limit_counts"), 19, "output_limit_count");
  fails(bad, ":7: the gain file: unknown key `output_limit_count`, did you mean `output_limit_counts`?");
  bad = good;
  bad.replace(bad.find("K_int", bad.find("[tuning]")), 5, "K_i");
  fails(bad, "[tuning]: unknown key `K_i`, did you mean `K_p`?");
  bad = good;
  bad.replace(bad.rfind("K_ff"), 4, "Kff");
  fails(bad, "joint 3: unknown key `Kff`, did you mean `K_ff`?");
}

TEST_CASE("base-sensor gains: gains the controller cannot keep finite are refused", "[io][basesensor]") {
  model::BaseSensorGainFile g;
  g.tuning = {188.0, 94.0, 0.03};
  g.joints = sim::joint_gains(sim::FineMotionSetup{}, g.tuning);
  g.joints.K_int[1] = 1e300;
  try {
    io::parse_basesensor_gains(io::format_basesensor_gains(g), "g.toml");
    FAIL("accepted K_int = 1e300");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()).find("joint 2: K_int = 1e+300 is above 1e9") != std::string::npos);
  }
}
