#include "loopsmith/model/hydraulic_joint.hpp"

#include <algorithm>
#include <cmath>

#include "loopsmith/runtime/hardware.hpp"

namespace loopsmith::model {

namespace {
// One RK4 step of (theta, omega, p) for time h, f(theta, omega, p, dtheta, domega, dp).
template <typename Derivative>
void rk4(HydraulicJointState& x, double h, Derivative&& f) {
  double k1t, k1w, k1p, k2t, k2w, k2p, k3t, k3w, k3p, k4t, k4w, k4p;
  f(x.theta, x.omega, x.p_load, k1t, k1w, k1p);
  f(x.theta + 0.5 * h * k1t, x.omega + 0.5 * h * k1w, x.p_load + 0.5 * h * k1p, k2t, k2w, k2p);
  f(x.theta + 0.5 * h * k2t, x.omega + 0.5 * h * k2w, x.p_load + 0.5 * h * k2p, k3t, k3w, k3p);
  f(x.theta + h * k3t, x.omega + h * k3w, x.p_load + h * k3p, k4t, k4w, k4p);
  x.theta += h / 6.0 * (k1t + 2 * k2t + 2 * k3t + k4t);
  x.omega += h / 6.0 * (k1w + 2 * k2w + 2 * k3w + k4w);
  x.p_load += h / 6.0 * (k1p + 2 * k2p + 2 * k3p + k4p);
}
}  // namespace

HydraulicJoint::HydraulicJoint(const HydraulicJointParams& p, double substep_s, bool locate_events)
    : p_(p), h_(substep_s), locate_(locate_events) {}

void HydraulicJoint::step(double u, double dt, double tau_ext) noexcept {
  u = std::clamp(u, runtime::kDacMinCounts, runtime::kDacMaxCounts);  // the valve sees no more than the DAC puts out
  if (locate_) {
    step_located(u, dt, tau_ext);
    return;
  }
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
    const double w_old = x.omega;
    rk4(x, h, f);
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

void HydraulicJoint::step_located(double u, double dt, double tau_ext) noexcept {
  const double D = p_.displacement_m3_rad, c = p_.volume_m3 / (4.0 * p_.bulk_modulus_pa);
  const double Ps = p_.supply_pressure_pa, fs = p_.stiction_nm;
  auto flow = [&](double P) {
    const double drop = std::max(Ps - (u >= 0.0 ? P : -P), 0.0);
    return p_.valve_gain * u * std::sqrt(drop);
  };
  auto tau_g = [&](double th) { return gravity ? gravity(th) : 0.0; };
  auto drive_at = [&](double th, double P) { return D * P - tau_g(th) + tau_ext; };
  // Stuck for time h: the pressure, semi-implicit in the leakage (stiff at stall).
  auto stuck_pressure = [&](double P, double h) { return (P + h * flow(P) / c) / (1.0 + h * p_.leakage / c); };
  // Slipping for time h: RK4 on (theta, omega, p), the friction's sign the velocity's at the start
  // of the step (it does not change inside one: a zero crossing is located and the step cut).
  auto slip = [&](HydraulicJointState& x, double h) {
    const double w0 = x.omega;
    const double sgn = w0 > 0 ? 1.0 : w0 < 0 ? -1.0 : (drive_at(x.theta, x.p_load) > 0 ? 1.0 : -1.0);
    auto f = [&](double th, double w, double P, double& dth, double& dw, double& dP) {
      const double tf = p_.coulomb_nm * sgn + p_.viscous * w;
      dth = w;
      dw = (D * P - tf - tau_g(th) + tau_ext) / p_.inertia;
      dP = (flow(P) - D * w - p_.leakage * P) / c;
    };
    rk4(x, h, f);
    return sgn;
  };
  const int n = std::max(1, static_cast<int>(std::ceil(dt / h_ - 1e-9)));
  const double h = dt / n;
  HydraulicJointState& x = x_;
  for (int i = 0; i < n; ++i) {
    double left = h;
    // A substep holds at most a few events; past them its rest runs as the unlocated step would.
    for (int events = 0; left > 0.0; ++events) {
      if (x.stuck) {
        const double d0 = std::abs(drive_at(x.theta, x.p_load));
        if (d0 > fs) {
          x.stuck = false;
          continue;
        }
        const double P1 = stuck_pressure(x.p_load, left), d1 = std::abs(drive_at(x.theta, P1));
        if (d1 <= fs || events >= 4) {
          x.omega = 0.0;
          x.p_load = P1;
          if (d1 > fs) x.stuck = false;
          left = 0.0;
          continue;
        }
        // Breakaway inside: where |drive| reaches the stiction, linearly between the ends.
        const double t = left * std::clamp((fs - d0) / (d1 - d0), 0.0, 1.0);
        x.p_load = stuck_pressure(x.p_load, t);
        x.stuck = false;
        left -= t;
        continue;
      }
      const HydraulicJointState before = x;
      const double sgn = slip(x, left);
      const bool crossed = sgn > 0 ? x.omega < 0.0 : x.omega > 0.0;
      if (!crossed || events >= 4) {
        // The Karnopp band: slowing to a stop without crossing zero.
        if (std::abs(x.omega) < p_.stick_velocity && std::abs(drive_at(x.theta, x.p_load)) <= fs) {
          x.omega = 0.0;
          x.stuck = true;
        }
        left = 0.0;
        continue;
      }
      // The velocity through zero inside: where, linearly between the ends; the step redone to
      // there, the velocity 0, then stuck or slipping back as the drive says.
      const double t = left * std::clamp(before.omega / (before.omega - x.omega), 0.0, 1.0);
      x = before;
      slip(x, t);
      x.omega = 0.0;
      x.stuck = std::abs(drive_at(x.theta, x.p_load)) <= fs;
      left -= t;
    }
  }
  const double sgn = x.omega > 0 ? 1.0 : x.omega < 0 ? -1.0 : 0.0;
  transmitted_ = x.stuck ? drive_at(x.theta, x.p_load) : D * x.p_load - (p_.coulomb_nm * sgn + p_.viscous * x.omega);
}

}  // namespace loopsmith::model
