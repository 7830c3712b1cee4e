// The loop that is checked is the loop that runs: given a gain file's sections, the margins, the
// drive peak and the limit-cycle loop are those of the sections at their own rate, not of the
// continuous design discretized again by Tustin. The reference evaluates the sections directly
// (their biquads at z = e^{jwT}) against the plant's ZOH worked by hand, on a dense grid.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <numbers>
#include <unistd.h>

#include "loopsmith/analysis/drive.hpp"
#include "loopsmith/analysis/limit_cycle.hpp"
#include "loopsmith/analysis/nichols.hpp"
#include "loopsmith/error.hpp"
#include "loopsmith/io/compensator_file.hpp"
#include "loopsmith/io/gain_file.hpp"
#include "loopsmith/io/plant_set.hpp"
#include "loopsmith/model/discrete_compensator.hpp"
#include "test_util.hpp"

using namespace loopsmith;
using C = std::complex<double>;

namespace {

constexpr double kRate = 120.0, kT = 1.0 / kRate;
// Table 1's plant 1, K / (s (a s^2 + b s + 1)).
constexpr double kK = 0.0005311, kA = 0.0007501, kB = 0.01935;

// A sign change of f in [lo, hi], by bisection to the last bits.
double root(const std::function<double(double)>& f, double lo, double hi) {
  const bool neg = f(lo) < 0.0;
  for (int i = 0; i < 200; ++i) {
    const double m = 0.5 * (lo + hi);
    ((f(m) < 0.0) == neg ? lo : hi) = m;
  }
  return 0.5 * (lo + hi);
}

struct Reference {
  double pm_deg = 0.0, w_c = 0.0, gm_db = 0.0, w_180 = 0.0, drive_peak = 0.0;
};

// The sampled loop L = D(z) P(z) on a log grid up to Nyquist: its gain crossover and phase
// crossover by bisection, and its drive peak |D / (1 + L)| theta_max by grid and golden section.
// delay_samples: whole samples of delay in the loop, z^-q on the unit circle.
Reference reference(const model::DiscreteCompensator& d, double theta_max, int delay_samples = 0) {
  auto L = [&](double w) {
    const C z = std::polar(1.0, w * kT);
    return d.at_z(z) * test::zoh_third_order_by_hand(kK, kA, kB, kT, z) * std::pow(z, -delay_samples);
  };
  Reference r;
  const int n = 100000;
  const double lo = 1e-3, hi = std::numbers::pi / kT * (1.0 - 1e-9);
  double prev_w = lo;
  C prev = L(lo);
  double best = 0.0, wb = lo;
  for (int i = 1; i < n; ++i) {
    const double w = lo * std::pow(hi / lo, static_cast<double>(i) / (n - 1));
    const C l = L(w);
    if ((std::abs(prev) > 1.0) != (std::abs(l) > 1.0) && r.w_c == 0.0) {
      r.w_c = root([&](double x) { return std::log(std::abs(L(x))); }, prev_w, w);
      r.pm_deg = 180.0 + std::arg(L(r.w_c)) * 180.0 / std::numbers::pi;
    }
    if ((prev.imag() < 0.0) != (l.imag() < 0.0) && l.real() < 0.0 && r.w_180 == 0.0) {
      r.w_180 = root([&](double x) { return L(x).imag(); }, prev_w, w);
      r.gm_db = -20.0 * std::log10(std::abs(L(r.w_180)));
    }
    const double v = std::abs(d.at(w) / (1.0 + l)) * theta_max;
    if (v > best) best = v, wb = w;
    prev = l;
    prev_w = w;
  }
  auto f = [&](double w) { return std::abs(d.at(w) / (1.0 + L(w))) * theta_max; };
  double a = wb / 1.001, b = wb * 1.001;
  for (int i = 0; i < 200; ++i) {
    const double m1 = a + 0.382 * (b - a), m2 = a + 0.618 * (b - a);
    if (f(m1) < f(m2)) a = m1; else b = m2;
  }
  r.drive_peak = std::max(best, f(0.5 * (a + b)));
  return r;
}

model::Plant plant1() {
  model::Plant p;
  p.name = "plant 1";
  p.tf = lti::TransferFunction(lti::Polynomial{kK}, lti::Polynomial{kA, kB, 1.0, 0.0});
  return p;
}

// Eq. 1 by the matched map: sections that are not Tustin's, as a gain file may hold them.
model::DiscreteCompensator matched_eq1(const model::Compensator& c) {
  model::DiscretizeOptions o;
  o.method = model::Discretization::kMatched;
  return model::discretize(c, kT, o);
}

}  // namespace

TEST_CASE("loop that runs: nichols checks a gain file's sections, not Tustin's of the design") {
  const auto comp = io::read_compensator(test::data_path("titan2/eq1_compensator.toml"));
  const auto d = matched_eq1(comp);
  const auto ref = reference(d, 5.0 * std::numbers::pi / 180.0);
  analysis::NicholsOptions opt;
  opt.sample_rate_hz = kRate;
  const auto tustin = analysis::analyze_nichols({plant1()}, &comp.tf, opt).loops[0].margins;
  opt.discrete = d;
  const auto runs = analysis::analyze_nichols({plant1()}, &comp.tf, opt).loops[0].margins;
  CHECK(runs.phase_margin_deg == Approx(ref.pm_deg).epsilon(0).margin(1e-7));
  CHECK(runs.w_gain_crossover_rad_s == Approx(ref.w_c).epsilon(1e-9));
  CHECK(runs.gain_margin_db == Approx(ref.gm_db).epsilon(0).margin(1e-7));
  CHECK(runs.w_phase_crossover_rad_s == Approx(ref.w_180).epsilon(1e-9));
  // Tustin's map is 8e-3 deg off the matched sections, far beyond the 1e-7 above: they were used.
  CHECK(std::abs(tustin.phase_margin_deg - runs.phase_margin_deg) > 1e-3);
}

TEST_CASE("loop that runs: the drive peak of a gain file's sections") {
  const auto comp = io::read_compensator(test::data_path("titan2/eq1_compensator.toml"));
  const auto d = matched_eq1(comp);
  analysis::DriveOptions opt;
  opt.sample_rate_hz = kRate;
  opt.discrete = d;
  const auto r = analysis::analyze_drive({plant1()}, comp.tf, opt);
  CHECK(r.plants[0].peak_counts == Approx(reference(d, opt.theta_max_rad).drive_peak).epsilon(1e-8));
}

TEST_CASE("loop that runs: the describing-function loop is the gain file's") {
  const auto comp = io::read_compensator(test::data_path("titan2/eq1_compensator.toml"));
  const auto d = matched_eq1(comp);
  analysis::LimitCycleAnalysisOptions opt;
  opt.sample_rate_hz = kRate;
  opt.discrete = d;
  const auto a = analysis::analyze_limit_cycles({plant1()}, comp, analysis::stick_slip_family(0.001, {5.0}), opt);
  REQUIRE_FALSE(a.cases.at(0).result.cycles.empty());
  for (const auto& y : a.cases[0].result.cycles) {
    // 1 + N(A) L(jw) = 0 with L evaluated directly from the sections and the hand ZOH.
    const C z = std::polar(1.0, y.w_rad_s * kT);
    const C L = d.at_z(z) * test::zoh_third_order_by_hand(kK, kA, kB, kT, z);
    const auto el = model::make_stick_slip(0.001, 5.0);
    CHECK(std::abs(1.0 + model::describing_function(*el, y.amplitude_rad) * L) < 1e-6);
  }
}

TEST_CASE("loop that runs: a rate that is not the sections' is refused") {
  const auto comp = io::read_compensator(test::data_path("titan2/eq1_compensator.toml"));
  const auto d = matched_eq1(comp);
  analysis::NicholsOptions n;
  n.sample_rate_hz = 200.0;
  n.discrete = d;
  CHECK_THROWS_AS(analysis::analyze_nichols({plant1()}, &comp.tf, n), UsageError);
  n.sample_rate_hz = 0.0;  // nor as a continuous loop
  CHECK_THROWS_AS(analysis::analyze_nichols({plant1()}, &comp.tf, n), UsageError);
  analysis::DriveOptions dr;
  dr.sample_rate_hz = 200.0;
  dr.discrete = d;
  CHECK_THROWS_AS(analysis::analyze_drive({plant1()}, comp.tf, dr), UsageError);
  analysis::LimitCycleAnalysisOptions lc;
  lc.sample_rate_hz = 200.0;
  lc.discrete = d;
  CHECK_THROWS_AS(analysis::analyze_limit_cycles({plant1()}, comp, analysis::stick_slip_family(0.001, {5.0}), lc),
                  UsageError);
}

TEST_CASE("loop that runs: a gain file's compute_delay_samples and a plant's delay_s are in every check, exactly z^-q") {
  const auto comp = io::read_compensator(test::data_path("titan2/eq1_compensator.toml"));
  const auto d = matched_eq1(comp);
  // A gain file of those sections with compute_delay_samples = 1, read back as the tools read it.
  model::GainFile g;
  model::GainFileJoint j;
  j.name = "elbow";
  j.sample_rate_hz = kRate;
  j.compensator = comp;
  j.discrete = d;
  j.compute_delay_samples = 1;
  g.joints.push_back(j);
  const auto path = std::filesystem::temp_directory_path() / ("loopsmith_delay_" + std::to_string(::getpid()) + ".toml");
  { std::ofstream(path) << io::format_gain_file(g); }
  const io::LoopCompensator lc = io::read_loop_compensator(path.string(), "");
  std::filesystem::remove(path);
  REQUIRE(lc.compute_delay_samples == 1);
  REQUIRE(lc.loop_delay_s(kRate) == kT);

  for (const double plant_delay_samples : {0.0, 3.0}) {
    model::Plant p = plant1();
    p.delay_s = plant_delay_samples * kT;
    const int q = 1 + static_cast<int>(plant_delay_samples);
    const auto ref = reference(d, 5.0 * std::numbers::pi / 180.0, q);
    analysis::NicholsOptions opt;
    opt.sample_rate_hz = kRate;
    opt.discrete = lc.discrete;
    opt.loop_delay_s = lc.loop_delay_s(kRate);
    const auto m = analysis::analyze_nichols({p}, &comp.tf, opt).loops[0].margins;
    CHECK(m.phase_margin_deg == Approx(ref.pm_deg).epsilon(0).margin(1e-7));
    CHECK(m.w_gain_crossover_rad_s == Approx(ref.w_c).epsilon(1e-9));
    CHECK(m.gain_margin_db == Approx(ref.gm_db).epsilon(0).margin(1e-7));
    CHECK(m.w_phase_crossover_rad_s == Approx(ref.w_180).epsilon(1e-9));
    analysis::DriveOptions dr;
    dr.sample_rate_hz = kRate;
    dr.discrete = lc.discrete;
    dr.loop_delay_s = opt.loop_delay_s;
    CHECK(analysis::analyze_drive({p}, comp.tf, dr).plants[0].peak_counts == Approx(ref.drive_peak).epsilon(1e-8));
    // The describing-function loop too: 1 + N(A) L = 0 on the delayed loop worked by hand.
    analysis::LimitCycleAnalysisOptions lo;
    lo.sample_rate_hz = kRate;
    lo.discrete = lc.discrete;
    lo.loop_delay_s = opt.loop_delay_s;
    const auto a = analysis::analyze_limit_cycles({p}, comp, analysis::stick_slip_family(0.001, {5.0}), lo);
    const auto el = model::make_stick_slip(0.001, 5.0);
    for (const auto& y : a.cases.at(0).result.cycles) {
      const C z = std::polar(1.0, y.w_rad_s * kT);
      const C L = d.at_z(z) * test::zoh_third_order_by_hand(kK, kA, kB, kT, z) * std::pow(z, -q);
      CHECK(std::abs(1.0 + model::describing_function(*el, y.amplitude_rad) * L) < 1e-6);
    }
  }
}

TEST_CASE("loop that runs: a delay beyond kMaxDelaySamples samples is refused, not a loop of a thousand states") {
  const auto comp = io::read_compensator(test::data_path("titan2/eq1_compensator.toml"));
  model::Plant p = plant1();
  p.delay_s = (model::kMaxDelaySamples + 0.5) * kT;
  analysis::NicholsOptions opt;
  opt.sample_rate_hz = kRate;
  CHECK_THROWS_AS(analysis::analyze_nichols({p}, &comp.tf, opt), UsageError);
  p.delay_s = model::kMaxDelaySamples * kT;  // at the limit: checked
  CHECK_NOTHROW(analysis::analyze_nichols({p}, &comp.tf, opt));
  opt.sample_rate_hz = 0.0;  // a continuous loop has no states of delay: any delay
  p.delay_s = 1.0;
  CHECK_NOTHROW(analysis::analyze_nichols({p}, &comp.tf, opt));
}
