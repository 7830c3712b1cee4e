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

HydraulicJoint::HydraulicJoint(const HydraulicJointParams& p, double substep_s) : p_(p), h_(substep_s) {}

void HydraulicJoint::step(double u, double dt, double tau_ext) noexcept {
  u = std::clamp(u, runtime::kDacMinCounts, runtime::kDacMaxCounts);  // the valve sees no more than the DAC puts out
  const double D = p_.displacement_m3_rad, c = p_.volume_m3 / (4.0 * p_.bulk_modulus_pa);
  const double Ps = p_.supply_pressure_pa;
  auto flow = [&](double P) {
    const double drop = std::max(Ps - (u >= 0.0 ? P : -P), 0.0);
    return p_.valve_gain * u * std::sqrt(drop);
  };
  auto tau_g = [&](double th) { return gravity ? gravity(th) : 0.0; };
  const int n = std::max(1, static_cast<int>(std::ceil(dt / h_ - 1e-9)));
  const double h = dt / n;
  for (int i = 0; i < n; ++i) {
    HydraulicJointState& x = x_;
    const double drive = D * x.p_load - tau_g(x.theta) + tau_ext;
    if (x.stuck && std::abs(drive) <= p_.stiction_nm) {
      // Stuck: only the pressure moves (the oil column against a wall).
      x.omega = 0.0;
      const double dp = (flow(x.p_load) - p_.leakage * x.p_load) / c;
      // Pressure: semi-implicit in the leakage (stiff at stall).
      x.p_load = (x.p_load + h * (dp + p_.leakage * x.p_load / c)) / (1.0 + h * p_.leakage / c);
      transmitted_ = drive;  // static: the friction holds what the actuator and load do not balance
      continue;
    }
    x.stuck = false;
    // Slipping: RK4 on (theta, omega, p).
    auto f = [&](double th, double w, double P, double& dth, double& dw, double& dP) {
      const double sgn = w > 0 ? 1.0 : w < 0 ? -1.0 : ((D * P - tau_g(th) + tau_ext) > 0 ? 1.0 : -1.0);
      const double tf = p_.coulomb_nm * sgn + p_.viscous * w;
      dth = w;
      dw = (D * P - tf - tau_g(th) + tau_ext) / p_.inertia;
      dP = (flow(P) - D * w - p_.leakage * P) / c;
    };
    double k1t, k1w, k1p, k2t, k2w, k2p, k3t, k3w, k3p, k4t, k4w, k4p;
    f(x.theta, x.omega, x.p_load, k1t, k1w, k1p);
    f(x.theta + 0.5 * h * k1t, x.omega + 0.5 * h * k1w, x.p_load + 0.5 * h * k1p, k2t, k2w, k2p);
    f(x.theta + 0.5 * h * k2t, x.omega + 0.5 * h * k2w, x.p_load + 0.5 * h * k2p, k3t, k3w, k3p);
    f(x.theta + h * k3t, x.omega + h * k3w, x.p_load + h * k3p, k4t, k4w, k4p);
    const double w_old = x.omega;
    x.theta += h / 6.0 * (k1t + 2 * k2t + 2 * k3t + k4t);
    x.omega += h / 6.0 * (k1w + 2 * k2w + 2 * k3w + k4w);
    x.p_load += h / 6.0 * (k1p + 2 * k2p + 2 * k3p + k4p);
    // Velocity through zero, or inside the band: stick if the drive cannot break stiction.
    if ((w_old > 0) != (x.omega > 0) || std::abs(x.omega) < p_.stick_velocity) {
      const double dr = D * x.p_load - tau_g(x.theta) + tau_ext;
      if (std::abs(dr) <= p_.stiction_nm) {
        x.omega = 0.0;
        x.stuck = true;
      }
    }
    const double sgn = x.omega > 0 ? 1.0 : x.omega < 0 ? -1.0 : 0.0;
    transmitted_ = D * x.p_load - (p_.coulomb_nm * sgn + p_.viscous * x.omega);
  }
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
