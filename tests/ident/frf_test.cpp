// sweep analyze against the ZOH response worked by hand (test_util.hpp), and the analyses
// against each other: found steps vs. the plan's step column, direct vs. indirect estimates.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <tuple>
#include <vector>

#include "loopsmith/error.hpp"
#include "loopsmith/ident/excitation.hpp"
#include "loopsmith/ident/frf.hpp"
#include "loopsmith/ident/rig_sim.hpp"
#include "loopsmith/io/frf_csv.hpp"
#include "loopsmith/io/log_csv.hpp"
#include "test_util.hpp"
#include "rig_log_table.hpp"

using namespace loopsmith;
using cd = std::complex<double>;

namespace {

constexpr double K = 0.0005311, A = 0.0007501, B = 0.01935;
const lti::TransferFunction kPlant1({K}, {A, B, 1.0, 0.0});

model::LogTable table_of(const model::RigLog& log, const std::vector<double>* w = nullptr) {
  return test::rig_log_table(log, w);
}

cd by_hand(double w, double fs) {
  return test::zoh_third_order_by_hand(K, A, B, 1.0 / fs, std::exp(cd(0.0, w / fs)));
}

}  // namespace

TEST_CASE("stepped sine: the ZOH response at every step, with and without the step column", "[ident][frf]") {
  ident::SteppedSineOptions p;
  p.amplitude_counts = 500.0;
  const auto e = ident::stepped_sine(p);
  ident::RigOptions rig;
  rig.bias_counts = 9.0;  // drift, which the fit's drift term takes
  const auto log = ident::simulate_rig(kPlant1, e.u, rig);
  const auto found = ident::analyze_stepped_sine(io::load_signals(table_of(log), {}));
  const auto told = ident::analyze_stepped_sine(io::load_signals(table_of(log, &e.w_rad_s), {}));
  const auto w = ident::step_frequencies(p);
  REQUIRE(found.w_rad_s.size() == w.size());
  REQUIRE(told.w_rad_s.size() == w.size());
  for (std::size_t i = 0; i < w.size(); ++i) {
    INFO("w = " << w[i]);
    CHECK(found.w_rad_s[i] == Approx(w[i]).epsilon(1e-4));  // refined under the DAC's rounding
    CHECK(told.w_rad_s[i] == w[i]);
    const cd h = by_hand(w[i], 120.0);
    // The DAC rounds the command to counts: 1e-3 of |H| is its scale at 500 counts.
    for (const auto* f : {&found, &told}) {
      CHECK(std::abs(f->h[i] / h - 1.0) < 2e-3);
      CHECK(f->coherence[i] > 0.99);  // the rounding, passed through P, is all the noise
    }
  }
  CHECK(found.method == "stepped-sine");
  CHECK(found.sample_rate_hz == 120.0);
}

TEST_CASE("chirp: Welch H1 of the first difference matches the ZOH response", "[ident][frf]") {
  ident::ChirpOptions c;
  c.amplitude_counts = 500.0;
  const auto e = ident::log_chirp(c);
  ident::RigOptions rig;
  rig.bias_counts = 9.0;
  const auto log = ident::simulate_rig(kPlant1, e.u, rig);
  const auto f = ident::analyze_welch(io::load_signals(table_of(log), {}));
  CHECK(f.method == "welch-h1");
  int inside = 0;
  for (std::size_t i = 0; i < f.w_rad_s.size(); ++i) {
    if (f.w_rad_s[i] < 3.0 || f.w_rad_s[i] > 120.0) continue;  // the taper ends the top
    ++inside;
    INFO("w = " << f.w_rad_s[i]);
    CHECK(std::abs(f.h[i] / by_hand(f.w_rad_s[i], 120.0) - 1.0) < 0.02);
  }
  CHECK(inside > 100);
}

TEST_CASE("closed loop: the indirect estimate S_ry / S_ru is not biased by fed-back noise", "[ident][frf]") {
  ident::ChirpOptions c;
  c.amplitude_counts = 0.05;
  c.limit_counts = 1.0;
  c.duration_s = 600.0;
  const auto e = ident::log_chirp(c);
  ident::RigOptions rig;
  rig.kp_counts_per_rad = 8000.0;
  rig.noise_rad = 5e-3;  // heavy sensor noise, fed back through the loop
  rig.seed = 4;
  const auto log = ident::simulate_rig(kPlant1, e.u, rig);
  const auto s = io::load_signals(table_of(log), {});
  const auto indirect = ident::analyze_welch(s);
  CHECK(indirect.method == "welch-indirect");
  // The direct estimate from the same log, by hiding r: Y/U is pulled towards -1/kp where
  // the loop feeds the noise back (the sensor noise n enters y and, through -kp, u).
  model::Signals direct_s = s;
  direct_s.r.clear();
  const auto direct = ident::analyze_welch(direct_s);
  // Scatter averages out over many bins; bias does not: compare the mean of ln(H / H_true).
  cd bias_indirect = 0, bias_direct = 0;
  int n = 0;
  for (std::size_t i = 0; i < indirect.w_rad_s.size(); ++i) {
    const double w = indirect.w_rad_s[i];
    if (w < 5.0 || w > 60.0) continue;
    const cd h = by_hand(w, 120.0);
    bias_indirect += std::log(indirect.h[i] / h);
    bias_direct += std::log(direct.h[i] / h);
    ++n;
  }
  REQUIRE(n > 50);
  CHECK(std::abs(bias_indirect) / n < 0.03);
  CHECK(std::abs(bias_direct) / n > 3.0 * std::abs(bias_indirect) / n);
}

TEST_CASE("FRF CSV round trip", "[ident][frf]") {
  model::FrequencyResponse f;
  f.w_rad_s = {1.0, 2.0, 3.0};
  f.h = {cd(1e-4, -3e-4), cd(-2e-5, -1e-4), cd(-3e-5, 2e-6)};
  f.coherence = {0.99, 0.98, 0.5};
  f.log_stddev = {0.001, 0.002, 0.1};
  f.sample_rate_hz = 120.0;
  f.method = "stepped-sine";
  f.source = "x.csv";
  const std::string text = io::format_frf_csv(f);
  const auto g = io::parse_frf_csv(io::parse_log_csv(text, "frf.csv"), text);
  CHECK(g.sample_rate_hz == 120.0);
  CHECK(g.method == "stepped-sine");
  for (std::size_t i = 0; i < 3; ++i) {
    CHECK(g.h[i] == f.h[i]);
    CHECK(g.coherence[i] == f.coherence[i]);
    CHECK(g.log_stddev[i] == Approx(f.log_stddev[i]));
  }
}

TEST_CASE("bad logs: where, and what is wrong", "[ident][frf][bad]") {
  auto check = [](const std::string& text, const std::string& what) {
    const auto t = io::parse_log_csv(text, "log.csv");
    CHECK_THROWS_WITH(io::load_signals(t, {}), Catch::Contains(what));
  };
  auto rows = [](int n, double dt_jump_at, bool back) {
    std::string s = "t,u,y\n";
    double t = 0;
    for (int k = 0; k < n; ++k) {
      s += std::to_string(t) + "," + std::to_string(std::sin(0.3 * k) * 100) + ",0\n";
      t += (k == dt_jump_at) ? (back ? -0.01 : 0.05) : 0.01;
    }
    return s;
  };
  check(rows(100, 40, true), "log.csv:43: time `t` does not increase");
  check(rows(100, 40, false), "log.csv:43: sampling is not uniform");
  check(rows(20, -1, false), "too short: 20 rows");
  check("t,u,y\n" + [] {
    std::string s;
    for (int k = 0; k < 100; ++k) s += std::to_string(k * 0.01) + ",5,0\n";
    return s;
  }(), "no excitation: column `u` is constant");
  check("t,u,y\n" + [] {
    std::string s;
    for (int k = 0; k < 100; ++k) s += std::to_string(k * 0.01) + "," + std::to_string(std::sin(0.3 * k) * 100) + ",0.25\n";
    return s;
  }(), "no motion: column `y` is constant (0.25)");
  check("t,u,q\n0,1,2\n", "no column `y` (choose another with `LogColumns::output`); the columns are: t, u, q");
  CHECK_THROWS_WITH(io::parse_log_csv("t,u,y\n0,1,2\n0.1,x,3\n", "log.csv"),
                    Catch::Contains("log.csv:3: column 2 (`u`), character 5: not a number"));
  CHECK_THROWS_WITH(io::parse_log_csv("t,u,y\n0,1,2\n0.1,,3\n", "log.csv"), Catch::Contains("log.csv:3: column 2"));
}

TEST_CASE("the clipped fraction of the command is measured", "[ident][frf][bad]") {
  std::string s = "t,u,y\n";
  for (int k = 0; k < 200; ++k) {
    const double u = std::clamp(3000.0 * std::sin(0.1 * k), -2048.0, 2047.0);
    s += std::to_string(k * 0.01) + "," + std::to_string(u) + "," + std::to_string(1e-3 * k) + "\n";  // y moves
  }
  const auto sig = io::load_signals(io::parse_log_csv(s, "log.csv"), {});
  int clipped = 0;
  for (int k = 0; k < 200; ++k) clipped += std::abs(3000.0 * std::sin(0.1 * k)) >= 2047.0;
  CHECK(sig.clipped_fraction == Approx(clipped / 200.0));
  CHECK(sig.clipped_fraction > 0.2);
}

namespace {
// The command alone, as a log: t and u (and y, which the detection does not read).
model::Signals command_only(const std::vector<double>& u, double fs) {
  model::Signals s;
  s.sample_time_s = 1.0 / fs;
  for (std::size_t k = 0; k < u.size(); ++k) {
    s.t.push_back(static_cast<double>(k) / fs);
    s.u.push_back(u[k]);
    s.y.push_back(0.0);
  }
  return s;
}
}  // namespace

TEST_CASE("method auto tells a chirp from a stepped sine, of several shapes", "[ident][frf]") {
  // Stepped sines: the default plan, few and many steps, short dwells, other rates and ranges.
  for (const auto& [steps, dwell, fs, wmin, wmax] :
       std::vector<std::tuple<int, double, double, double, double>>{{30, 4.0, 120.0, 2.0, 150.0},
                                                                    {8, 3.0, 120.0, 1.0, 60.0},
                                                                    {60, 4.0, 200.0, 2.0, 300.0},
                                                                    {15, 10.0, 1000.0, 5.0, 1500.0},
                                                                    {4, 3.0, 50.0, 0.5, 20.0}}) {
    ident::SteppedSineOptions p;
    p.steps = steps;
    p.dwell_cycles = dwell;
    p.sample_rate_hz = fs;
    p.w_min_rad_s = wmin;
    p.w_max_rad_s = wmax;
    const auto e = ident::stepped_sine(p);
    INFO("stepped: " << steps << " steps, " << fs << " Hz, " << wmin << ".." << wmax << " rad/s");
    CHECK(ident::looks_stepped(command_only(e.u, fs)));
  }
  // Chirps: the bundled one's shape, fast and very slow sweeps, narrow and wide ranges, and a
  // linear chirp made here (the library's are logarithmic).
  for (const auto& [duration, fs, wmin, wmax] : std::vector<std::tuple<double, double, double, double>>{
           {120.0, 120.0, 2.0, 150.0}, {30.0, 120.0, 2.0, 150.0}, {1200.0, 120.0, 2.0, 150.0},
           {120.0, 120.0, 20.0, 40.0}, {300.0, 1000.0, 1.0, 2000.0}}) {
    ident::ChirpOptions c;
    c.duration_s = duration;
    c.sample_rate_hz = fs;
    c.w_min_rad_s = wmin;
    c.w_max_rad_s = wmax;
    const auto e = ident::log_chirp(c);
    INFO("log chirp: " << duration << " s, " << fs << " Hz, " << wmin << ".." << wmax << " rad/s");
    CHECK_FALSE(ident::looks_stepped(command_only(e.u, fs)));
  }
  std::vector<double> lin;
  const double fs = 120.0, T = 200.0, w0 = 1.0, w1 = 100.0;
  for (double t = 0.0; t < T; t += 1.0 / fs) lin.push_back(300.0 * std::sin(w0 * t + 0.5 * (w1 - w0) / T * t * t));
  CHECK_FALSE(ident::looks_stepped(command_only(lin, fs)));
}

TEST_CASE("method auto on the bundled logs: the chirp is a chirp, the stepped sines are stepped", "[ident][frf]") {
  for (const char* f : {"posture1_stepped.csv", "posture2_stepped.csv", "posture2_closed_loop.csv"})
    CHECK(ident::looks_stepped(io::load_signals(io::read_log_csv(test::data_path(std::string("titan2/logs/") + f)), {})));
  CHECK_FALSE(ident::looks_stepped(io::load_signals(io::read_log_csv(test::data_path("titan2/logs/posture1_chirp.csv")), {})));
}

TEST_CASE("stepped sine: noise and harmonic distortion against a cubic's closed form", "[ident][frf]") {
  // A type-0 plant (no drift) seen through y = x + eps x^3: on x = X sin(theta), x^3 =
  // X^3 (3 sin(theta) - sin(3 theta)) / 4, so the third harmonic's amplitude is eps X^3 / 4 against
  // the fundamental's X + 3 eps X^3 / 4 (the fifth is 0): distortion_db is their ratio in dB, X the
  // fundamental the analysis reports. Noise of sigma rad: noise_db = 20 log10(sigma / (X / sqrt 2)).
  // Without the cubic, no step is flagged; with it, most are.
  // Above 126 rad/s at 120 Hz the third harmonic lies beyond Nyquist (377 rad/s) and folds, as the
  // rig's sampling folds it: measured there too (at 150 rad/s it folds onto the second, 300 rad/s,
  // and is left out).
  const lti::TransferFunction plant({0.002}, {0.005, 1.0});  // 2 mrad/count, 200 rad/s lag
  ident::SteppedSineOptions p;
  p.amplitude_counts = 300.0;
  const auto e = ident::stepped_sine(p);
  ident::RigOptions rig;
  const double sigma = 2e-3;  // the DAC's rounding, through the plant, adds under 0.05 dB to it
  rig.noise_rad = sigma;
  rig.resolver_count_rad = 0.0;
  int measured = 0, aliased = 0;  // steps where the harmonic stands 20 dB above its floor; folded
  for (const double eps : {0.0, 0.5}) {
    auto log = ident::simulate_rig(plant, e.u, rig);
    for (double& y : log.y) y += eps * y * y * y;
    const auto f = ident::analyze_stepped_sine(io::load_signals(table_of(log, &e.w_rad_s), {}));
    REQUIRE(f.distortion_db.size() == f.w_rad_s.size());
    for (std::size_t i = 0; i < f.w_rad_s.size(); ++i) {
      INFO("eps " << eps << ", w = " << f.w_rad_s[i]);
      const double X = std::abs(f.h[i]) * p.amplitude_counts;  // the fundamental, as measured
      // The noise's variance from ~100 samples a step scatters by ~14 % (0.6 dB): 3 of those. (With
      // the cubic, the noise is multiplied by 1 + 3 eps x^2 too: checked without it.)
      if (eps == 0.0) CHECK(f.noise_db[i] == Approx(20.0 * std::log10(sigma / (X / std::sqrt(2.0)))).margin(1.8));
      if (eps > 0.0) {
        // X measured is X0 + 3 eps X0^3 / 4; the harmonic eps X0^3 / 4: solve for X0 first.
        double X0 = X;
        for (int it = 0; it < 50; ++it) X0 = X - 0.75 * eps * X0 * X0 * X0;
        const double expected = 20.0 * std::log10(eps * X0 * X0 * X0 / 4.0 / X);
        // The harmonic's estimate scatters by the floor's amplitude relative to it: 3 of those.
        const double scatter_db = 8.686 * std::pow(10.0, (f.distortion_floor_db[i] - expected) / 20.0);
        if (expected > f.distortion_floor_db[i] + 20.0) {
          CHECK(f.distortion_db[i] == Approx(expected).margin(0.05 + 3.0 * scatter_db));
          ++measured;
          aliased += 3.0 * f.w_rad_s[i] > std::numbers::pi * 120.0;
        }
      }
    }
    const auto bad = ident::distorted_points(f);
    if (eps == 0.0) {
      CHECK(bad.empty());  // a linear plant with noise: never flagged
    } else {
      CHECK(bad.size() > f.w_rad_s.size() / 2);  // flagged where the harmonic stands above the noise
    }
  }
  CHECK(measured >= 12);
  CHECK(aliased >= 1);  // 129 rad/s: the third harmonic at 388 rad/s folds to 366
}
