// The hydraulic joint ([HDTS] Fig. 6) built from a Table 1 plant: its linearization in
// motion is the plant; simulated around a sliding operating point, its measured frequency
// response is the local linearization worked by hand; stalled, it settles at the pressure the
// square-root valve law and the leakage give in closed form.
#include <catch2/catch.hpp>
#include <cmath>

#include "loopsmith/error.hpp"
#include "loopsmith/ident/fit.hpp"
#include "loopsmith/ident/frf.hpp"
#include "loopsmith/ident/rig_sim.hpp"
#include "loopsmith/sim/hydraulic_joint.hpp"
#include "loopsmith/io/log_csv.hpp"
#include "test_util.hpp"

using namespace loopsmith;
using cd = std::complex<double>;

namespace {
const lti::TransferFunction kPlant1({0.0005311}, {0.0007501, 0.01935, 1.0, 0.0});
}

TEST_CASE("a joint built from a plant linearizes to that plant", "[sim][hydraulic]") {
  for (const double stall : {20.0, 40.0, 100.0}) {
    sim::FromPlantOptions o;
    o.stall_counts = stall;
    const auto p = sim::from_plant(kPlant1, o);
    const auto l = sim::linearization(p);
    const auto d = l.den().descending();
    CHECK(l.num()[0] / d[2] == Approx(0.0005311).epsilon(1e-10));
    CHECK(d[0] / d[2] == Approx(0.0007501).epsilon(1e-10));
    CHECK(d[1] / d[2] == Approx(0.01935).epsilon(1e-10));
    // The damping comes from viscous friction, not leakage: K_ce b is a small part of D^2.
    CHECK(p.viscous > 0.0);
    CHECK(p.leakage * p.viscous < 0.05 * p.displacement_m3_rad * p.displacement_m3_rad);
    CHECK(p.torque_capacity_nm() == Approx(1200.0));
    CHECK(p.stiction_nm == Approx(180.0));
    CHECK(p.coulomb_nm == Approx(120.0));
  }
  // A plant damped less than the leakage alone would damp it cannot be built this way.
  sim::FromPlantOptions leaky;
  leaky.stall_counts = 5000.0;
  CHECK_THROWS_WITH(sim::from_plant(lti::TransferFunction({0.0006}, {0.0007, 0.0005, 1.0, 0.0}), leaky),
                    Catch::Contains("is damped less than the valve's leakage"));
  // One damped far beyond any valve and cylinder (zeta 5e+149) is refused for that reason, not
  // as "damped less" (its fixed point runs away to inf - inf).
  CHECK_THROWS_WITH(sim::from_plant(lti::TransferFunction({1.0}, {1.0, 1e150, 1.0, 0.0})),
                    Catch::Contains("zeta 5e+149, wn 1 rad/s) cannot be built as a hydraulic joint"));
}

TEST_CASE("stalled, the joint settles at the pressure of the valve law", "[sim][hydraulic]") {
  auto p = sim::from_plant(kPlant1);
  p.stiction_nm = 1e9;  // clamped
  for (const double u : {40.0, 100.0}) {
    sim::HydraulicJoint j(p);
    for (int k = 0; k < 4000; ++k) j.step(u, 1e-2);  // 40 s: the stalled pressure's time constant is ~2 s
    // K_v u sqrt(P_s - P) = C_l P, for y = sqrt(P_s - P): C_l y^2 + K_v u y - C_l P_s = 0.
    const double Kv = p.valve_gain, Cl = p.leakage, Ps = p.supply_pressure_pa;
    const double y = (-Kv * u + std::sqrt(Kv * Kv * u * u + 4 * Cl * Cl * Ps)) / (2 * Cl);
    CHECK(j.state().p_load == Approx(Ps - y * y).epsilon(1e-6));
    CHECK(j.state().theta == 0.0);
    // A small part of the valve range stalls the joint near supply pressure.
    if (u == 100.0) CHECK(j.state().p_load > 0.75 * Ps);
  }
}

TEST_CASE("sliding, the simulated response is the local linearization", "[sim][hydraulic]") {
  const auto p = sim::from_plant(kPlant1);
  // Operating point: sliding at w0, D P0 = tau_c + b w0, K_v u0 sqrt(P_s - P0) = D w0 + C_l P0.
  const double w0 = 0.05, D = p.displacement_m3_rad, Ps = p.supply_pressure_pa;
  const double P0 = (p.coulomb_nm + p.viscous * w0) / D;
  const double u0 = (D * w0 + p.leakage * P0) / (p.valve_gain * std::sqrt(Ps - P0));
  // Local linearization by hand: K_q = K_v sqrt(P_s - P0), K_c = K_v u0 / (2 sqrt(P_s - P0)).
  const double Kq = p.valve_gain * std::sqrt(Ps - P0), Kce = p.valve_gain * u0 / (2 * std::sqrt(Ps - P0)) + p.leakage;
  const double c = p.volume_m3 / (4 * p.bulk_modulus_pa), N = D * D + Kce * p.viscous;
  const lti::TransferFunction local({Kq * D / N}, {c * p.inertia / N, (p.inertia * Kce + p.viscous * c) / N, 1.0, 0.0});
  const double fs = 1000.0, A = 4.0;
  for (const double w : {3.0, 15.0, 36.0, 60.0}) {
    sim::HydraulicJoint j(p);
    j.state() = {0.0, w0, P0, false};
    model::LogTable t;
    t.source = "sim";
    t.names = {"t", "u", "y", "w_rad_s"};
    t.columns.resize(4);
    const int n = static_cast<int>(std::ceil(12.0 * 2 * M_PI / w * fs)) + 2000;
    for (int k = 0; k < n; ++k) {
      const double tk = k / fs, du = A * std::sin(w * tk);
      t.columns[0].push_back(tk);
      t.columns[1].push_back(du);
      t.columns[2].push_back(j.state().theta);
      t.columns[3].push_back(w);
      t.lines.push_back(k + 2);
      j.step(u0 + du, 1.0 / fs);
      REQUIRE(j.state().omega > 0.0);  // it keeps sliding: friction stays Coulomb + viscous
    }
    ident::SteppedSineAnalysisOptions so;
    so.discard_fraction = 0.3;
    const auto f = ident::analyze_stepped_sine(io::load_signals(t, {}), so);
    REQUIRE(f.w_rad_s.size() == 1);
    // The input is held for each 1 ms step: compare with the ZOH of the linearization at 1 kHz.
    const cd want = ident::model_response(local, {w}, fs)[0];
    INFO("w = " << w << ": |H| " << std::abs(f.h[0]) << " vs " << std::abs(want) << ", phase "
                << std::arg(f.h[0] / want) * 180 / M_PI << " deg");
    CHECK(std::abs(f.h[0] / want - 1.0) < 0.01);
    // The plant it was built from is the linearization at P_L = 0, u = 0: sliding against
    // Coulomb friction (P0 = 12 % of P_s, u0 > 0) the valve's flow gain is lower by
    // sqrt(1 - P0 / P_s) and its pressure-flow slope K_c > 0 adds to the leakage, which is
    // the whole difference at low frequency.
    if (w == 3.0) {
      const double expected = std::sqrt(1.0 - P0 / Ps) * (D * D + p.leakage * p.viscous) / N;
      CHECK(std::abs(f.h[0]) / std::abs(ident::model_response(kPlant1, {w}, fs)[0]) == Approx(expected).epsilon(0.002));
    }
  }
}

TEST_CASE("sweep sim's hydraulic rig: the rig's instruments around the joint, the plant at small commands", "[sim][hydraulic]") {
  // Without friction and at 5 counts (the valve's square root and flow-pressure slope then
  // negligible), the hydraulic rig's log is the linear rig's log of the linearization
  // (ident::simulate_rig, the plant under the zero-order hold): within 0.5 % of the motion. Both
  // go through model::run_rig: the same commands, the same seeded noise.
  const lti::TransferFunction plant({0.0005311}, {0.0007501, 0.01935, 1.0, 0.0});
  sim::FromPlantOptions fo;
  fo.coulomb_fraction = fo.stiction_fraction = 0.0;
  const auto p = sim::from_plant(plant, fo);
  std::vector<double> e;
  for (int k = 0; k < 1200; ++k) e.push_back(5.0 * std::sin(4.0 * k / 120.0) + (k > 600 ? 3.0 * std::sin(30.0 * k / 120.0) : 0.0));
  ident::RigOptions rig;
  rig.noise_rad = 1e-7;
  rig.seed = 9;
  const auto hyd = sim::simulate_hydraulic_rig(p, e, rig);
  const auto lin = ident::simulate_rig(sim::linearization(p), e, rig);
  REQUIRE(hyd.y.size() == lin.y.size());
  double peak = 0.0, worst = 0.0;
  for (std::size_t k = 0; k < lin.y.size(); ++k) {
    CHECK(hyd.u[k] == lin.u[k]);
    peak = std::max(peak, std::abs(lin.y[k]));
    worst = std::max(worst, std::abs(hyd.y[k] - lin.y[k]));
  }
  INFO("peak " << peak << " rad, worst difference " << worst << " rad");
  CHECK(peak > 1e-3);
  CHECK(worst < 5e-3 * peak);
  // With its friction the joint sticks where the linear one moves: the logs part.
  fo.coulomb_fraction = 0.10;
  fo.stiction_fraction = 0.15;
  const auto stuck = sim::simulate_hydraulic_rig(sim::from_plant(plant, fo), e, rig);
  double moved = 0.0;
  for (double y : stuck.y) moved = std::max(moved, std::abs(y));
  CHECK(moved < 0.5 * peak);
}
