#include "loopsmith/analysis/drive.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <random>

#include "loopsmith/analysis/qft.hpp"
#include "loopsmith/io/compensator_file.hpp"
#include "loopsmith/io/plant_set.hpp"
#include "test_util.hpp"

using namespace loopsmith;
using C = std::complex<double>;

namespace {

// The independent reference: a dense log grid of |f(w)|, the best point refined by
// golden-section search.
std::pair<double, double> grid_peak(const std::function<double(double)>& f, double lo, double hi) {
  const int n = 200000;
  double best = -1.0, wb = lo;
  for (int i = 0; i < n; ++i) {
    const double w = lo * std::pow(hi / lo, static_cast<double>(i) / (n - 1));
    const double v = f(w);
    if (v > best) {
      best = v;
      wb = w;
    }
  }
  double a = wb / 1.001, b = wb * 1.001;
  for (int i = 0; i < 200; ++i) {
    const double m1 = a + 0.382 * (b - a), m2 = a + 0.618 * (b - a);
    if (f(m1) < f(m2)) a = m1; else b = m2;
  }
  const double w = 0.5 * (a + b);
  return {std::max(best, f(w)), w};
}

}  // namespace

TEST_CASE("drive: Eq. 1 on Table 1 peaks agree with a dense grid, and all are under 60 dB (Fig. 10)") {
  const auto set = io::read_plant_set(test::data_path("titan2/elbow_plants.toml"));
  const auto comp = io::read_compensator(test::data_path("titan2/eq1_compensator.toml"));
  analysis::DriveOptions opt;  // 5 deg, 1000 counts
  const auto r = analysis::analyze_drive(set.plants, comp.tf, opt);
  REQUIRE(r.plants.size() == 4);
  for (std::size_t i = 0; i < 4; ++i) {
    const auto& P = set.plants[i].tf;
    auto f = [&](double w) {
      const C gc = comp.tf.at(w);
      return std::abs(gc / (1.0 + gc * P.at(w))) * opt.theta_max_rad;
    };
    const auto [peak, w] = grid_peak(f, 1e-3, 1e4);
    CHECK(r.plants[i].peak_counts == Approx(peak).epsilon(1e-9));
    CHECK(r.plants[i].w_peak_rad_s == Approx(w).epsilon(1e-4));
    CHECK(r.plants[i].peak_db < 60.0);
    CHECK(r.plants[i].pass);
  }
  CHECK(r.all_pass());
}

TEST_CASE("drive: the sampled loop agrees with a grid on the z-domain response") {
  const auto comp = io::read_compensator(test::data_path("titan2/eq1_compensator.toml"));
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(0.5, 1.5);
  const double T = 1.0 / 120.0;
  for (int i = 0; i < 40; ++i) {
    const double K = 0.0005311 * u(rng), a = 0.0007501 * u(rng), b = 0.01935 * u(rng);
    const lti::TransferFunction P(lti::Polynomial{K}, lti::Polynomial{a, b, 1.0, 0.0});
    analysis::DriveOptions opt;
    opt.sample_rate_hz = 120.0;
    const auto d = analysis::drive_peak(comp.tf, P, opt);
    auto f = [&](double w) {
      const C z = std::polar(1.0, w * T);
      const C gc = comp.tf((2.0 / T) * (z - 1.0) / (z + 1.0));
      return std::abs(gc / (1.0 + gc * test::zoh_third_order_by_hand(K, a, b, T, z))) * opt.theta_max_rad;
    };
    const auto [peak, w] = grid_peak(f, 1e-3, std::numbers::pi / T * (1 - 1e-9));
    CHECK(d.peak_counts == Approx(peak).epsilon(1e-8));
    CHECK(d.w_peak_rad_s == Approx(w).epsilon(1e-4));
  }
}

TEST_CASE("drive: an unstable loop fails, and a limit below the peak fails") {
  const auto set = io::read_plant_set(test::data_path("titan2/elbow_plants.toml"));
  const auto comp = io::read_compensator(test::data_path("titan2/eq1_compensator.toml"));
  analysis::DriveOptions opt;
  opt.limit_counts = 270.0;  // between plant 2's 269.7 and plant 1's 274.7
  const auto r = analysis::analyze_drive(set.plants, comp.tf, opt);
  CHECK_FALSE(r.plants[0].pass);
  CHECK(r.plants[1].pass);
  const lti::TransferFunction hot(20.0 * comp.tf.num(), comp.tf.den());
  const auto u = analysis::drive_peak(hot, set.plants[1].tf, {});
  CHECK_FALSE(u.closed_loop_stable);
  CHECK_FALSE(u.pass);
}

TEST_CASE("qft: a nominal value is in a bound exactly when some plant breaks the spec there") {
  const auto set = io::read_plant_set(test::data_path("titan2/elbow_plants.toml"));
  const auto comp = io::read_compensator(test::data_path("titan2/eq1_compensator.toml"));
  analysis::QftOptions opt;
  opt.mu_db = 3.0;
  opt.delta_db = 6.0;
  opt.control_effort = true;
  opt.phase_points = 73;
  const auto q = analysis::analyze_qft(set.plants, comp.tf, opt);
  REQUIRE(q.bounds.size() == 3 * opt.w_design_rad_s.size());
  const double U = opt.limit_counts / opt.theta_max_rad;
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> ug(-40.0, 60.0);
  for (const auto& b : q.bounds) {
    const C p0 = set.plants[0].tf.at(b.w_rad_s);
    for (std::size_t k = 0; k < b.phase_deg.size(); ++k) {
      for (int t = 0; t < 20; ++t) {
        const double g = ug(rng);
        bool forbidden = false;
        for (const auto& [lo, hi] : b.forbidden_db[k]) forbidden = forbidden || (g > lo && g < hi);
        // Directly: L0 = 10^(g/20) e^(j phi), L_i = L0 P_i / P0.
        const C l0 = std::polar(std::pow(10.0, g / 20.0), b.phase_deg[k] * std::numbers::pi / 180.0);
        bool violated = false;
        for (const auto& p : set.plants) {
          const C li = l0 * p.tf.at(b.w_rad_s) / p0;
          double v = 0, bound = 0;
          switch (b.spec) {
            case analysis::QftSpec::kRobustStability: v = std::abs(li / (1.0 + li)); bound = std::pow(10.0, 0.15); break;
            case analysis::QftSpec::kSensitivity: v = std::abs(1.0 / (1.0 + li)); bound = std::pow(10.0, 0.3); break;
            case analysis::QftSpec::kControlEffort: v = std::abs(l0 / p0 / (1.0 + li)); bound = U; break;
          }
          violated = violated || v > bound;
        }
        CHECK(forbidden == violated);
      }
    }
  }
  CHECK(q.all_pass());  // Eq. 1 meets these specs on Table 1
}
