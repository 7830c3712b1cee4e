// fit-plant's estimators against exact data (the model's own response, evaluated by the hand
// ZOH formula or the continuous transfer function), the bias a continuous fit of sampled data
// has, the time-domain extras (bias, deadzone), and standard deviations against Monte Carlo.
#include <catch2/catch.hpp>
#include <cmath>
#include <fmt/format.h>

#include "loopsmith/ident/excitation.hpp"
#include "loopsmith/ident/fit.hpp"
#include "loopsmith/ident/frf.hpp"
#include "loopsmith/ident/rig_sim.hpp"
#include "loopsmith/io/atomic_file.hpp"
#include "loopsmith/io/log_csv.hpp"
#include "test_util.hpp"
#include "rig_log_table.hpp"

using namespace loopsmith;
using cd = std::complex<double>;

namespace {

constexpr double K = 0.0006001, A = 0.0007029, B = 0.007587;  // Table 1, plant 2

model::FrequencyResponse exact_zoh(double fs) {
  model::FrequencyResponse f;
  f.sample_rate_hz = fs;
  for (const double w : lti::log_grid(2.0, 150.0, 40)) {
    f.w_rad_s.push_back(w);
    f.h.push_back(test::zoh_third_order_by_hand(K, A, B, 1.0 / fs, std::exp(cd(0.0, w / fs))));
    f.coherence.push_back(1.0);
  }
  return f;
}

model::Signals signals_of(const model::RigLog& log) { return io::load_signals(test::rig_log_table(log), {}); }

}  // namespace

TEST_CASE("the ZOH fit recovers the plant from its exact sampled response", "[ident][fit]") {
  ident::FitOptions o;
  o.sample_rate_hz = 120.0;
  const auto f = ident::fit_frequency_response(exact_zoh(120.0), o);
  REQUIRE(f.converged);
  CHECK(f.theta[0] == Approx(K).epsilon(1e-7));
  CHECK(f.theta[1] == Approx(A).epsilon(1e-7));
  CHECK(f.theta[2] == Approx(B).epsilon(1e-7));
  CHECK(f.wn_rad_s == Approx(1.0 / std::sqrt(A)).epsilon(1e-7));
  CHECK(f.zeta == Approx(B / (2.0 * std::sqrt(A))).epsilon(1e-6));
  CHECK(f.mag_error_db < 1e-6);
  CHECK(f.phase_error_deg < 1e-6);
}

TEST_CASE("a continuous fit of 120 Hz data is biased, the ZOH fit is not", "[ident][fit]") {
  // The ZOH's lag at the resonance (about wT/2 = 8.6 deg at 36 rad/s) reads as damping and
  // frequency the plant does not have.
  ident::FitOptions cont;
  const auto c = ident::fit_frequency_response(exact_zoh(120.0), cont);
  const double wn = 1.0 / std::sqrt(A), zeta = B / (2.0 * std::sqrt(A));
  INFO(fmt::format("continuous: wn {} zeta {}", c.wn_rad_s, c.zeta));
  CHECK((std::abs(c.zeta / zeta - 1.0) > 0.05 || std::abs(c.wn_rad_s / wn - 1.0) > 0.01));
  // ... and its phase misfit is of the size of the hold's lag.
  CHECK(c.phase_error_deg > 1.0);
}

TEST_CASE("other structures: a lead-lag plant with a zero and no integrator", "[ident][fit]") {
  // P(s) = (0.2 s + 2) / (0.01 s^2 + 0.05 s + 1), continuous data.
  const lti::TransferFunction p({0.2, 2.0}, {0.01, 0.05, 1.0});
  model::FrequencyResponse f;
  for (const double w : lti::log_grid(0.5, 100.0, 60)) {
    f.w_rad_s.push_back(w);
    f.h.push_back(p.at(w));
    f.coherence.push_back(1.0);
  }
  ident::FitOptions o;
  o.structure = {1, 2, 0};
  const auto fit = ident::fit_frequency_response(f, o);
  REQUIRE(fit.converged);
  const std::vector<double> truth = {0.2, 2.0, 0.01, 0.05};
  for (std::size_t i = 0; i < truth.size(); ++i) CHECK(fit.theta[i] == Approx(truth[i]).epsilon(1e-7));
  // No integrator: no velocity gain (its static gain 2 is in num/den), null in JSON.
  CHECK(std::isnan(fit.velocity_gain));
  CHECK(std::isnan(fit.velocity_gain_stddev));
  CHECK_THROWS(ident::fit_frequency_response(f, {{3, 2, 0}}));  // not strictly proper
}

TEST_CASE("time domain: bias, initial position and a deadzone from a noise-free log", "[ident][fit]") {
  const lti::TransferFunction p({K}, {A, B, 1.0, 0.0});
  ident::SteppedSineOptions plan;
  plan.amplitude_counts = 300.0;
  plan.steps = 12;
  ident::RigOptions rig;
  rig.bias_counts = 14.0;
  rig.deadzone_counts = 20.0;
  const auto s = signals_of(ident::simulate_rig(p, ident::stepped_sine(plan).u, rig));
  ident::FitOptions o;
  o.sample_rate_hz = 120.0;
  o.deadzone = true;
  const auto start = ident::fit_frequency_response(ident::analyze_stepped_sine(s), o);
  const auto fit = ident::fit_time_domain(s, start, o);
  INFO(fit.message);
  REQUIRE(fit.converged);
  CHECK(fit.bias_counts == Approx(14.0).epsilon(1e-5));
  CHECK(fit.deadzone_counts == Approx(20.0).epsilon(1e-5));
  CHECK(std::abs(fit.y0_rad) < 1e-9);
  CHECK(fit.theta[0] == Approx(K).epsilon(1e-6));
  CHECK(fit.theta[1] == Approx(A).epsilon(1e-6));
  CHECK(fit.theta[2] == Approx(B).epsilon(1e-6));
  CHECK(fit.nrmse_fit_percent > 99.999);
}

TEST_CASE("reported standard deviations match the scatter over noise seeds", "[ident][fit]") {
  const lti::TransferFunction p({K}, {A, B, 1.0, 0.0});
  ident::ChirpOptions plan;
  plan.amplitude_counts = 400.0;
  plan.duration_s = 60.0;
  const auto e = ident::log_chirp(plan);
  std::vector<double> ks, wns, sd_k, sd_wn;
  for (std::uint64_t seed = 1; seed <= 24; ++seed) {
    ident::RigOptions rig;
    rig.noise_rad = 2e-3;  // white sensor noise: the output-error model's own assumption
    rig.bias_counts = 5.0;
    rig.seed = seed;
    const auto s = signals_of(ident::simulate_rig(p, e.u, rig));
    ident::FitOptions o;
    o.sample_rate_hz = 120.0;
    const auto fit = ident::fit_time_domain(s, ident::fit_frequency_response(ident::analyze_welch(s), o), o);
    REQUIRE(fit.converged);
    ks.push_back(fit.velocity_gain);
    wns.push_back(fit.wn_rad_s);
    sd_k.push_back(fit.velocity_gain_stddev);
    sd_wn.push_back(fit.wn_stddev);
  }
  auto stddev = [](const std::vector<double>& v) {
    double m = 0, s = 0;
    for (double x : v) m += x;
    m /= static_cast<double>(v.size());
    for (double x : v) s += (x - m) * (x - m);
    return std::sqrt(s / static_cast<double>(v.size() - 1));
  };
  auto mean = [](const std::vector<double>& v) {
    double m = 0;
    for (double x : v) m += x;
    return m / static_cast<double>(v.size());
  };
  // 24 samples: the sample standard deviation is within about +-30 % of the true one (2 sigma).
  INFO(fmt::format("K: scatter {} reported {}; wn: scatter {} reported {}", stddev(ks), mean(sd_k), stddev(wns), mean(sd_wn)));
  CHECK(stddev(ks) / mean(sd_k) == Approx(1.0).margin(0.4));
  CHECK(stddev(wns) / mean(sd_wn) == Approx(1.0).margin(0.4));
}

TEST_CASE("a fit that cannot converge says so and keeps its best parameters", "[ident][fit][bad]") {
  auto f = exact_zoh(120.0);
  for (auto& h : f.h) h *= std::exp(cd(0.0, 2.5));  // a phase no such plant has
  ident::FitOptions o;
  o.sample_rate_hz = 120.0;
  o.max_iterations = 2;
  const auto fit = ident::fit_frequency_response(f, o);
  CHECK_FALSE(fit.converged);
  CHECK_FALSE(fit.message.empty());
  CHECK(fit.theta.size() == 3);
  for (const double v : fit.theta) CHECK(std::isfinite(v));
}

TEST_CASE("an over-parameterized fit reports the joint's mode, not a spurious pair", "[ident][fit]") {
  // Two extra poles on the bundled third-order log: the fit's extra pair went to 1160 rad/s
  // (past Nyquist, zeta 0.04) and was reported as wn and zeta. They are the lowest complex pair's,
  // the joint's: Table 1's plant 1 is 36.51 rad/s, zeta 0.3533, and the default fit agrees.
  const std::string path = test::data_path("titan2/logs/posture1_stepped.csv");
  const std::string text = io::read_file(path, io::kMaxCsvBytes);
  ident::PlantFitJob job;
  const auto plain = ident::fit_plant(io::parse_log_csv(text, path), text, "p", job);
  job.fit.structure.poles = 4;
  const auto over = ident::fit_plant(io::parse_log_csv(text, path), text, "p", job);
  INFO("wn " << over.fit.wn_rad_s << ", zeta " << over.fit.zeta);
  CHECK(over.fit.wn_rad_s == Approx(plain.fit.wn_rad_s).epsilon(2e-3));
  CHECK(over.fit.zeta == Approx(plain.fit.zeta).epsilon(1e-2));
  CHECK(plain.fit.wn_rad_s == Approx(36.512).epsilon(2e-3));
}

TEST_CASE("closed loop: reported standard deviations match the scatter over noise seeds", "[ident][fit]") {
  // The issue: closed-loop bias 4.99822 +- 0.000054 against a truth of 5, 33 sigma off. Over 24
  // seeds of closed-loop chirp logs (a P loop of 8000 counts/rad around the plant, white sensor
  // noise), the scatter of each estimate over the mean reported standard deviation is between
  // 0.7 and 1.4 (a 24-sample standard deviation is within about +-30 % of the true one), and the
  // mean estimate is within 3 reported sigma / sqrt(24) ... of the truth: no bias the stddev hides.
  const lti::TransferFunction p({K}, {A, B, 1.0, 0.0});
  ident::ChirpOptions plan;
  plan.amplitude_counts = 0.05;  // a reference [rad]
  plan.limit_counts = 1.0;
  plan.duration_s = 60.0;
  const auto e = ident::log_chirp(plan);
  struct Est {
    std::vector<double> v, sd;
  } k, wn, zeta, bias;
  for (std::uint64_t seed = 1; seed <= 24; ++seed) {
    ident::RigOptions rig;
    rig.noise_rad = 2e-3;
    rig.bias_counts = 5.0;
    rig.kp_counts_per_rad = 8000.0;
    rig.seed = seed;
    const auto s = signals_of(ident::simulate_rig(p, e.u, rig));
    ident::FitOptions o;
    o.sample_rate_hz = 120.0;
    const auto fit = ident::fit_time_domain(s, ident::fit_frequency_response(ident::analyze_welch(s), o), o);
    REQUIRE(fit.converged);
    k.v.push_back(fit.velocity_gain), k.sd.push_back(fit.velocity_gain_stddev);
    wn.v.push_back(fit.wn_rad_s), wn.sd.push_back(fit.wn_stddev);
    zeta.v.push_back(fit.zeta), zeta.sd.push_back(fit.zeta_stddev);
    bias.v.push_back(fit.bias_counts), bias.sd.push_back(fit.bias_stddev);
  }
  auto mean = [](const std::vector<double>& v) {
    double m = 0;
    for (double x : v) m += x;
    return m / static_cast<double>(v.size());
  };
  auto stddev = [&](const std::vector<double>& v) {
    const double m = mean(v);
    double s = 0;
    for (double x : v) s += (x - m) * (x - m);
    return std::sqrt(s / static_cast<double>(v.size() - 1));
  };
  const std::pair<const char*, const Est*> all[] = {{"K", &k}, {"wn", &wn}, {"zeta", &zeta}, {"bias", &bias}};
  const double truth[] = {K, 1.0 / std::sqrt(A), B / (2.0 * std::sqrt(A)), 5.0};
  for (std::size_t i = 0; i < 4; ++i) {
    const auto& [name, est] = all[i];
    const double ratio = stddev(est->v) / mean(est->sd);
    const double off = (mean(est->v) - truth[i]) / (mean(est->sd) / std::sqrt(24.0));
    INFO(fmt::format("{}: mean {:.8g} (truth {:.8g}), scatter {:.3g}, reported {:.3g}, ratio {:.3f}, mean off by {:.2f} sigma_mean",
                     name, mean(est->v), truth[i], stddev(est->v), mean(est->sd), ratio, off));
    CHECK(ratio > 0.7);
    CHECK(ratio < 1.4);
    CHECK(std::abs(off) < 4.0);
  }
}
