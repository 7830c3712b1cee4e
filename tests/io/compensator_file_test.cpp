#include "loopsmith/io/compensator_file.hpp"
#include "loopsmith/io/gain_file.hpp"

#include <catch2/catch.hpp>

#include "loopsmith/error.hpp"
#include "test_util.hpp"

using namespace loopsmith;

TEST_CASE("compensator: the bundled Eq. 1 in the paper's form") {
  const auto c = io::read_compensator(test::data_path("titan2/eq1_compensator.toml"));
  CHECK(c.form == model::Compensator::Form::kPaper);
  CHECK(c.gain == 10000.0);
  CHECK(c.zeros_rad_s == std::vector<double>{0.2});
  CHECK(c.poles_rad_s == std::vector<double>{0.06, 15.0});
  CHECK(c.ki == 100.0);
  // Gc(j1) by the formula.
  const std::complex<double> s(0.0, 1.0);
  const auto expected = 10000.0 * (s / 0.2 + 1.0) / ((s / 0.06 + 1.0) * (s / 15.0 + 1.0)) + 100.0 / s;
  CHECK(std::abs(c.tf(s) - expected) < 1e-9 * std::abs(expected));
}

TEST_CASE("compensator: num/den form") {
  const auto c = io::parse_compensator("[compensator]\nnum = [2.0, 1.0]\nden = [1.0, 0.0]\n", "c.toml");
  CHECK(c.form == model::Compensator::Form::kPolynomial);
  CHECK(c.tf.type() == 1);
}

TEST_CASE("compensator: bad input") {
  auto msg = [](const std::string& text) -> std::string {
    try {
      io::parse_compensator(text, "c.toml");
    } catch (const InputError& e) {
      return e.what();
    }
    return "no error";
  };
  CHECK_THAT(msg("x = 1\n"), Catch::Contains("no [compensator] table"));
  CHECK_THAT(msg("[compensator]\n"), Catch::Contains("is empty"));
  CHECK_THAT(msg("[compensator]\ngain = 1.0\nnum = [1.0]\nden = [1.0]\n"), Catch::Contains("mixes the two forms"));
  CHECK_THAT(msg("[compensator]\nzeros_rad_s = [1.0]\n"), Catch::Contains("has no `gain`"));
  CHECK_THAT(msg("[compensator]\ngain = 1.0\nzeros_rad_s = [-1.0]\npoles_rad_s = [2.0]\n"),
             Catch::Contains("c.toml:3: `zeros_rad_s`"));
  CHECK_THAT(msg("[compensator]\ngain = 1.0\nzeros_rad_s = [1.0, 2.0]\npoles_rad_s = [2.0]\n"),
             Catch::Contains("improper"));
  CHECK_THAT(msg("[compensator]\ngain = \"big\"\n"), Catch::Contains("must be a number"));
  CHECK_THAT(msg("[compensator]\ngain = 1e400\n"), Catch::Contains("c.toml:2"));
}

TEST_CASE("compensator file: an unknown key is refused, with the key it was likely meant to be") {
  try {
    io::parse_compensator("[compensator]\ngain = 10.0\nzero_rad_s = [0.2]\npoles_rad_s = [15.0]\n", "c.toml");
    FAIL("a misspelt zeros_rad_s was read as no zeros");
  } catch (const InputError& e) {
    CHECK(e.line() == 3);
    CHECK_THAT(std::string(e.what()), Catch::Contains("did you mean `zeros_rad_s`?"));
  }
}

TEST_CASE("gain file: an unknown key in [joint.runtime] is refused") {
  const std::string text =
      "format = \"loopsmith-gains\"\nversion = 1\n[[joint]]\nname = \"elbow\"\nsample_rate_hz = 120\n"
      "[joint.compensator]\ngain = 10000\nzeros_rad_s = [0.2]\npoles_rad_s = [0.06, 15]\nki = 100\n"
      "[joint.discrete]\nmethod = \"tustin\"\nsections = [[176.57350368299117, 0.2940441360249526, -176.27945954696622, "
      "-1.8818530661452284, 0.8819118749724334]]\nki = 100\n"
      "[joint.runtime]\noutput_limit_counts = 2047\nintegral_limit_counts = 1000\nintegral_limit_count = 10\n";
  try {
    io::parse_gain_file(text, "g.toml");
    FAIL("integral_limit_count (a typo) was ignored");
  } catch (const InputError& e) {
    CHECK(e.line() == 18);
    CHECK_THAT(std::string(e.what()), Catch::Contains("unknown key `integral_limit_count`") &&
                                          Catch::Contains("did you mean `integral_limit_counts`?"));
  }
}

namespace {
const std::string kGainHead =
    "format = \"loopsmith-gains\"\nversion = 1\n[[joint]]\nname = \"elbow\"\nsample_rate_hz = 120\n"
    "[joint.compensator]\ngain = 10000\nzeros_rad_s = [0.2]\npoles_rad_s = [0.06, 15]\nki = 100\n";
const std::string kGainDiscrete =
    "[joint.discrete]\nmethod = \"tustin\"\nsections = [[176.57350368299117, 0.2940441360249526, -176.27945954696622, "
    "-1.8818530661452284, 0.8819118749724334]]\nki = 100\n"
    "[joint.runtime]\noutput_limit_counts = 2047\nintegral_limit_counts = 1000\n";
}  // namespace

TEST_CASE("delay: a compensator's delay_s is read, negative, non-number or in a gain file refused") {
  const auto c = io::parse_compensator("[compensator]\nnum = [2.0, 1.0]\nden = [1.0, 0.0]\ndelay_s = 0.004\n", "c.toml");
  CHECK(c.delay_s == 0.004);
  CHECK(io::parse_compensator("[compensator]\nnum = [2.0, 1.0]\nden = [1.0, 0.0]\n", "c.toml").delay_s == 0.0);
  for (const char* bad : {"delay_s = -0.001", "delay_s = \"4ms\"", "delay_s = nan", "delay_s = inf"}) {
    INFO(bad);
    CHECK_THROWS_AS(io::parse_compensator(std::string("[compensator]\nnum = [2.0]\nden = [1.0, 0.0]\n") + bad + "\n", "c.toml"),
                    InputError);
  }
  try {
    io::parse_gain_file(kGainHead + "delay_s = 0.002\n" + kGainDiscrete, "g.toml");
    FAIL("a gain file's compensator delay was accepted, and would not run");
  } catch (const InputError& e) {
    CHECK(e.line() == 11);
    CHECK_THAT(std::string(e.what()), Catch::Contains("compute_delay_samples"));
  }
}

TEST_CASE("delay: a gain file's compute_delay_samples is 0 or 1, written and read back") {
  CHECK(io::parse_gain_file(kGainHead + kGainDiscrete, "g.toml").joints[0].compute_delay_samples == 0);
  auto g = io::parse_gain_file(kGainHead + kGainDiscrete + "compute_delay_samples = 1\n", "g.toml");
  CHECK(g.joints[0].compute_delay_samples == 1);
  CHECK(io::parse_gain_file(io::format_gain_file(g), "again.toml").joints[0].compute_delay_samples == 1);
  for (const char* bad : {"2", "-1", "1.0", "true", "\"1\""}) {
    INFO(bad);
    try {
      io::parse_gain_file(kGainHead + kGainDiscrete + "compute_delay_samples = " + bad + "\n", "g.toml");
      FAIL("accepted");
    } catch (const InputError& e) {
      CHECK(e.line() == 18);
      CHECK_THAT(std::string(e.what()), Catch::Contains("compute_delay_samples must be the integer 0"));
    }
  }
}
