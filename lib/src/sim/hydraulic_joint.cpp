#include "loopsmith/sim/hydraulic_joint.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>

#include "loopsmith/error.hpp"
#include "loopsmith/runtime/hardware.hpp"

namespace loopsmith::sim {

HydraulicJointParams from_plant(const lti::TransferFunction& plant, const FromPlantOptions& o) {
  const auto& n = plant.num();
  const auto& d = plant.den();
  if (n.degree() != 0 || d.degree() != 3 || d[0] != 0.0 || !(d[1] > 0.0) || !(d[2] > 0.0) || !(d[3] > 0.0) ||
      !(n[0] > 0.0))
    throw UsageError("a hydraulic joint is built from K / (a s^3 + b s^2 + s) with K, a, b > 0");
  const double K = n[0] / d[1], a = d[3] / d[1], bf = d[2] / d[1];
  HydraulicJointParams p;
  p.supply_pressure_pa = o.supply_pressure_pa;
  p.bulk_modulus_pa = o.bulk_modulus_pa;
  p.volume_m3 = o.volume_m3;
  p.displacement_m3_rad = o.torque_capacity_nm / o.supply_pressure_pa;
  const double D = p.displacement_m3_rad;
  double c = p.volume_m3 / (4.0 * p.bulk_modulus_pa);
  // Fixed point on N = D^2 + K_ce b (K_ce b is a small correction).
  double N = D * D, Kq = 0.0, Kce = 0.0, J = 0.0, b = 0.0;
  bool settled = false;
  for (int it = 0; it < 100 && !settled; ++it) {
    Kq = K * N / D;
    Kce = Kq * o.stall_counts / o.supply_pressure_pa;
    if (o.inertia > 0.0) {
      J = o.inertia;
      c = a * N / J;
    } else {
      J = a * N / c;
    }
    b = (bf * N - J * Kce) / c;
    if (!(b > 0.0)) break;  // the leakage alone damps more than the plant: no joint (below)
    const double next = D * D + Kce * b;
    settled = std::abs(next - N) <= 1e-15 * N;
    N = next;
  }
  const double zeta = bf / (2.0 * std::sqrt(a));
  if (std::isfinite(b) && !(b > 0.0))
    throw UsageError(fmt::format("the plant (zeta {:.3g}) is damped less than the valve's leakage alone would damp "
                                 "it: raise the valve's stiffness (a smaller stall command than {} counts)",
                                 zeta, o.stall_counts));
  // The fixed point settles when the leakage's share K_ce b of N is small, as in every real
  // joint; a plant damped far beyond what a valve and cylinder give (zeta 1e+149) makes it run
  // away to inf, which is not the "damped too little" above.
  if (!(settled && std::isfinite(N) && std::isfinite(b) && std::isfinite(J)))
    throw UsageError(fmt::format("the plant (zeta {:.3g}, wn {:.3g} rad/s) cannot be built as a hydraulic joint: its "
                                 "damping is beyond what the valve's leakage and the cylinder give (the parameters do "
                                 "not settle)",
                                 zeta, 1.0 / std::sqrt(a)));
  p.bulk_modulus_pa = p.volume_m3 / (4.0 * c);
  p.valve_gain = Kq / std::sqrt(p.supply_pressure_pa);
  p.leakage = Kce;  // K_c = 0 at u = 0: the pressure-flow slope in motion is the leakage
  p.inertia = J;
  p.viscous = b;
  p.coulomb_nm = o.coulomb_fraction * o.torque_capacity_nm;
  p.stiction_nm = o.stiction_fraction * o.torque_capacity_nm;
  return p;
}

lti::TransferFunction linearization(const HydraulicJointParams& p) {
  const double D = p.displacement_m3_rad, c = p.volume_m3 / (4.0 * p.bulk_modulus_pa);
  const double Kq = p.valve_gain * std::sqrt(p.supply_pressure_pa), Kce = p.leakage;
  const double N = D * D + Kce * p.viscous;
  return {lti::Polynomial{Kq * D / N}, lti::Polynomial{c * p.inertia / N, (p.inertia * Kce + p.viscous * c) / N, 1.0, 0.0}};
}

namespace {
class HydraulicRigJoint final : public model::RigJoint {
 public:
  HydraulicRigJoint(const HydraulicJointParams& p, double T) : joint_(p), T_(T) {}
  double position() const override { return joint_.state().theta; }
  void hold(double v) override { joint_.step(v, T_); }

 private:
  HydraulicJoint joint_;
  double T_;
};
}  // namespace

std::string describe(const HydraulicJointParams& p) {
  const lti::TransferFunction lin = linearization(p);
  return fmt::format("hydraulic joint built from the plant: linearization in motion {:.6g} / ({:.6g} s^3 + {:.6g} s^2 + s); "
                     "friction {:g} Nm Coulomb, {:g} Nm stiction of {:g} Nm capacity",
                     lin.num()[0], lin.den()[3], lin.den()[2], p.coulomb_nm, p.stiction_nm, p.torque_capacity_nm());
}

model::RigLog simulate_hydraulic_rig(const HydraulicJointParams& p, const std::vector<double>& excitation,
                                     const model::RigInstruments& o) {
  o.validate();
  HydraulicRigJoint joint(p, 1.0 / o.sample_rate_hz);
  return model::run_rig(joint, excitation, o);
}

}  // namespace loopsmith::sim
