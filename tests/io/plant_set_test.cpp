#include "loopsmith/io/plant_set.hpp"

#include <algorithm>
#include <catch2/catch.hpp>
#include <fmt/format.h>

#include "loopsmith/error.hpp"
#include "test_util.hpp"

using namespace loopsmith;

namespace {
// The InputError a text raises, or a failure.
InputError error_of(const std::string& text) {
  try {
    io::parse_plant_set(text, "set.toml");
  } catch (const InputError& e) {
    return e;
  }
  FAIL("no error for:\n" << text);
  return InputError("", 0, "");
}
}  // namespace

TEST_CASE("plant set: reads the bundled Table 1 set") {
  const auto s = io::read_plant_set(test::data_path("titan2/elbow_plants.toml"));
  REQUIRE(s.plants.size() == 4);
  CHECK(s.plants[0].name == "plant 1");
  CHECK(s.plants[0].tf.num().descending() == std::vector<double>{0.0005311});
  CHECK(s.plants[0].tf.den().descending() == std::vector<double>{0.0007501, 0.01935, 1.0, 0.0});
  CHECK(s.plants[0].reference_poles.size() == 3);
  CHECK(s.plants[3].line > s.plants[0].line);
}

TEST_CASE("plant set: integers are numbers, a missing name gets one") {
  const auto s = io::parse_plant_set("[[plant]]\nnum = [2]\nden = [1, 3, 0]\n", "x.toml");
  REQUIRE(s.plants.size() == 1);
  CHECK(s.plants[0].name == "plant 1");
  CHECK(s.plants[0].tf.type() == 1);
}

TEST_CASE("plant set: bad input names file, line and rule") {
  SECTION("TOML syntax error") {
    const auto e = error_of("[[plant]]\nname = \"a\"\nnum = [1.0,\nden = [1.0]\n");
    CHECK(e.file() == "set.toml");
    CHECK(e.line() >= 3);
    CHECK_THAT(e.what(), Catch::Contains("TOML syntax error"));
  }
  SECTION("no den") {
    const auto e = error_of("# comment\n[[plant]]\nname = \"a\"\nnum = [1.0]\n");
    CHECK(e.line() == 2);
    CHECK_THAT(e.what(), Catch::Contains("has no `den`"));
  }
  SECTION("no num") {
    CHECK_THAT(error_of("[[plant]]\nden = [1.0, 2.0]\n").what(), Catch::Contains("has no `num`"));
  }
  SECTION("zero leading coefficient") {
    const auto e = error_of("[[plant]]\nnum = [1.0]\n\nden = [0.0, 1.0, 2.0]\n");
    CHECK(e.line() == 4);
    CHECK_THAT(e.what(), Catch::Contains("leading coefficient of `den` is 0"));
  }
  SECTION("non-finite coefficient") {
    const auto e = error_of("[[plant]]\nnum = [nan]\nden = [1.0, 2.0]\n");
    CHECK(e.line() == 2);
    CHECK_THAT(e.what(), Catch::Contains("not a finite number"));
    CHECK_THAT(error_of("[[plant]]\nnum = [1.0]\nden = [inf, 2.0]\n").what(), Catch::Contains("not a finite number"));
  }
  SECTION("improper") {
    CHECK_THAT(error_of("[[plant]]\nnum = [1.0, 2.0, 3.0]\nden = [1.0, 2.0]\n").what(),
               Catch::Contains("improper transfer function"));
  }
  SECTION("wrong types") {
    CHECK_THAT(error_of("[[plant]]\nnum = \"1.0\"\nden = [1.0, 2.0]\n").what(), Catch::Contains("must be an array"));
    CHECK_THAT(error_of("[[plant]]\nnum = [1.0, \"x\"]\nden = [1.0, 2.0]\n").what(),
               Catch::Contains("must be a number, not a string"));
    CHECK_THAT(error_of("[[plant]]\nname = 3\nnum = [1.0]\nden = [1.0, 2.0]\n").what(),
               Catch::Contains("`name` of plant 1 must be a string"));
    CHECK_THAT(error_of("plant = 3\n").what(), Catch::Contains("array of tables"));
  }
  SECTION("empty set, empty array, duplicate key") {
    CHECK_THAT(error_of("# nothing\n").what(), Catch::Contains("no [[plant]] table"));
    CHECK_THAT(error_of("[[plant]]\nnum = []\nden = [1.0, 2.0]\n").what(), Catch::Contains("is empty"));
    CHECK_THAT(error_of("[[plant]]\nnum = [1.0]\nnum = [2.0]\nden = [1.0, 2.0]\n").what(),
               Catch::Contains("TOML syntax error"));
  }
}

TEST_CASE("plant set: a missing file is an InputError naming it") {
  CHECK_THROWS_WITH(io::read_plant_set("/nonexistent/plants.toml"),
                    Catch::StartsWith("/nonexistent/plants.toml: cannot open"));
}

TEST_CASE("plant set: format and parse round-trip") {
  const auto s = io::read_plant_set(test::data_path("titan2/elbow_plants.toml"));
  const auto t = io::parse_plant_set(io::format_plant_set(s), "again.toml");
  REQUIRE(t.plants.size() == s.plants.size());
  for (std::size_t i = 0; i < s.plants.size(); ++i) {
    CHECK(t.plants[i].name == s.plants[i].name);
    CHECK(t.plants[i].tf.num() == s.plants[i].tf.num());
    CHECK(t.plants[i].tf.den() == s.plants[i].tf.den());
    CHECK(t.plants[i].reference_poles == s.plants[i].reference_poles);
  }
}

TEST_CASE("plant set: a large set read in pieces equals the set read whole") {
  std::string text = "# a large set\n";
  for (int i = 0; i < 40000; ++i) {
    text += "[[plant]]\n";
    if (i % 3) text += fmt::format("name = \"posture {}\"\n", i);
    text += fmt::format("num = [{}]\nden = [0.0007501, 0.01935, 1.0, 0.0]\n\n", 0.0005 + 1e-8 * i);
  }
  REQUIRE(text.size() > (2u << 20));
  const auto set = io::parse_plant_set(text, "big.toml");
  REQUIRE(set.plants.size() == 40000);
  for (int i : {0, 1, 2, 3, 19999, 20000, 20001, 39999}) {
    const auto& p = set.plants[static_cast<std::size_t>(i)];
    CHECK(p.name == (i % 3 ? fmt::format("posture {}", i) : fmt::format("plant {}", i + 1)));
    CHECK(p.tf.num()[0] == 0.0005 + 1e-8 * i);
    // Line of the [[plant]] header: 1 comment line, then 4 or 5 lines a plant.
    int line = 2;
    for (int k = 0; k < i; ++k) line += k % 3 ? 5 : 4;
    CHECK(p.line == line);
  }
  // An error far into the file names the file's own line.
  std::string bad = text + "[[plant]]\nnum = [1.0]\n";
  const int expected_line = static_cast<int>(std::count(bad.begin(), bad.end(), '\n')) - 1;
  try {
    io::parse_plant_set(bad, "big.toml");
    FAIL("no error");
  } catch (const InputError& e) {
    CHECK(e.line() == expected_line);
    CHECK_THAT(e.what(), Catch::Contains("plant 40001 has no `den`"));
  }
}

TEST_CASE("plant set: an unknown key is refused at its line, with the key it was likely meant to be") {
  // A typo'd `den` once meant a plant read without... nothing: the reader now names it.
  const auto e = error_of("[[plant]]\nname = \"p\"\nnum = [1.0]\nden = [1.0, 1.0]\ndne = [1.0, 2.0, 0.0]\n");
  CHECK(e.line() == 5);
  CHECK_THAT(std::string(e.what()), Catch::Contains("unknown key `dne`") && Catch::Contains("did you mean `den`?"));
  const auto r = error_of("plants = 3\n[[plant]]\nnum = [1.0]\nden = [1.0, 1.0]\n");
  CHECK(r.line() == 1);
  CHECK_THAT(std::string(r.what()), Catch::Contains("unknown key `plants`") && Catch::Contains("did you mean `plant`?"));
  // fit-plant's record of the fit is accepted.
  CHECK_NOTHROW(io::parse_plant_set("[[plant]]\nnum = [1.0]\nden = [1.0, 1.0, 0.0]\npoles = [[0.0, 0.0], [-1.0, 0.0]]\n"
                                    "velocity_gain = 1.0\n[plant.fit]\nsource = \"x\"\n[plant.stddev]\nnum = [0.1]\n",
                                    "fit.toml"));
}

TEST_CASE("plant set: two plants of one name are refused, naming both lines") {
  const auto e = error_of("[[plant]]\nname = \"a\"\nnum = [1.0]\nden = [1.0, 1.0]\n[[plant]]\nname = \"a\"\nnum = [2.0]\nden = [1.0, 2.0]\n");
  CHECK(e.line() == 5);
  CHECK_THAT(std::string(e.what()), Catch::Contains("a second plant named \"a\"") && Catch::Contains("line 1"));
}

TEST_CASE("plant set: a numerator of [0.0] is refused as [0, 0] is") {
  const auto e = error_of("[[plant]]\nnum = [0.0]\nden = [1.0, 1.0]\n");
  CHECK_THAT(std::string(e.what()), Catch::Contains("`num` is [0]"));
  const auto f = error_of("[[plant]]\nnum = [0, 0]\nden = [1.0, 1.0]\n");
  CHECK_THAT(std::string(f.what()), Catch::Contains("leading coefficient of `num` is 0"));
}

TEST_CASE("plant set: delay_s is read, written back, and refused when it is not a time >= 0") {
  const std::string head = "[[plant]]\nname = \"p\"\nnum = [50.0]\nden = [0.02, 1.0, 0.0]\n";
  const auto s = io::parse_plant_set(head + "delay_s = 0.0125\n", "p.toml");
  CHECK(s.plants[0].delay_s == 0.0125);
  CHECK(io::parse_plant_set(io::format_plant_set(s), "again.toml").plants[0].delay_s == 0.0125);
  CHECK(io::parse_plant_set(head, "p.toml").plants[0].delay_s == 0.0);
  // P(jw) carries it: the phase of e^{-jw tau}.
  const double w = 7.0;
  CHECK(std::abs(s.plants[0].at(w) - s.plants[0].tf.at(w) * std::polar(1.0, -w * 0.0125)) < 1e-15 * std::abs(s.plants[0].at(w)));
  for (const char* bad : {"delay_s = -1e-3", "delay_s = \"12ms\"", "delay_s = nan", "delay_s = [0.01]"}) {
    INFO(bad);
    try {
      io::parse_plant_set(head + bad + "\n", "p.toml");
      FAIL("accepted");
    } catch (const InputError& e) {
      CHECK(e.line() == 5);
      CHECK_THAT(std::string(e.what()), Catch::Contains("delay_s"));
    }
  }
}

TEST_CASE("plant set: a friction fit's bootstrap is said in a comment, and the set reads back with its deviations") {
  model::FittedPlant p;
  p.name = "joint";
  p.source = "sticky.csv";
  p.sample_rate_hz = 120.0;
  auto& f = p.fit;
  f.converged = true;
  f.domain = "time";
  f.theta = {0.0005311, 0.0007501, 0.01935};
  f.theta_stddev = {1e-7, 1e-6, 2e-5};
  f.tf = lti::TransferFunction(lti::Polynomial{0.0005311}, lti::Polynomial{0.0007501, 0.01935, 1.0, 0.0});
  f.velocity_gain = 0.0005311;
  f.wn_rad_s = 36.51;
  f.zeta = 0.3533;
  f.friction = model::PlantFriction{0.003, 4.0, 8e-6, 0.011};
  model::FitBootstrap b;
  b.replicates = 24;
  b.noise_rad = 2.35e-4;
  b.count_rad = 0.00153398;
  b.coulomb_deflection_curvature_stddev = 1.9e-6;
  b.stiction_ratio_curvature_stddev = 0.0059;
  f.bootstrap = b;
  const std::string text = io::format_fitted_plant_set({p});
  CHECK_THAT(text, Catch::Contains("# Standard deviations from 24 refits of logs simulated from this fit (fit-plant --bootstrap: "
                                   "noise 0.235 mrad, counts of 1.534 mrad),\n# not from the curvature (which gave d 1.9e-06 "
                                   "rad, r 0.0059)."));
  const auto back = io::parse_plant_set(text, "fitted.toml");
  REQUIRE(back.plants.size() == 1);
  REQUIRE(back.plants[0].friction);
  CHECK(back.plants[0].friction->coulomb_deflection_stddev == Approx(8e-6));
  CHECK(back.plants[0].friction->stiction_ratio_stddev == Approx(0.011));
  // Without a bootstrap, no such comment.
  f.bootstrap.reset();
  CHECK_THAT(io::format_fitted_plant_set({p}), !Catch::Contains("refits"));
}
