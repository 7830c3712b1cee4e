// P + base-sensor control ([MFBS] Eqs. 8-9): an outer proportional position loop sets the
// joint torque wanted, an inner integral torque loop drives the valve until the torque the
// base sensor reads through the joint (Eq. 6) is that torque:
//     tau_des = K_p (q_d - q)                                                     (Eq. 9)
//     V       = K_ff tau_des + K_int * integral of (tau_des - tau_est) dt           (Eq. 8)
//     tau_est = A(q) (W_base - W_gravity)
// with W_gravity the base wrench latched at the start of the motion (fine motion: gravity is
// taken as constant, [MFBS] section 2). Friction never reaches the base sensor, so the torque
// loop does not see it and drives through it.
// Real-time: fixed sizes, no allocation, noexcept; the integral is clamped at +-integral_limit.
// A reference, position or wrench that is not finite (or a command that would not be) puts the
// controller in its safe state in the same period: every command 0, the integrals held, a
// latched fault that only start() clears, as ServoComp does.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "loopsmith/runtime/hardware.hpp"
#include "loopsmith/runtime/base_sensor.hpp"

namespace loopsmith::runtime {

template <int N>
struct BaseSensorGains {
  std::array<double, N> K_p{};    ///< position to torque. Unit: [Nm/rad]
  std::array<double, N> K_ff{};   ///< torque feedforward. Unit: [counts/Nm]
  std::array<double, N> K_int{};  ///< torque integral. Unit: [counts/(Nm s)]
  double integral_limit_counts = kDacMaxCounts;  ///< clamp on each integral term. Unit: [counts]
  double output_limit_counts = kDacMaxCounts;    ///< Unit: [counts]
};

enum class BaseSensorStatus : std::uint8_t {
  kOk = 0,
  kFault = 3,  ///< safe state: commands 0 until start()
};

template <int N>
class BaseSensorController {
 public:
  BaseSensorController(const BaseSensorEstimator<N>& estimator, const BaseSensorGains<N>& gains, double sample_time_s)
      : est_(estimator), g_(gains), T_(sample_time_s) {}

  /// Latches the gravity wrench (call at rest, at the start of a motion), clears the integrals
  /// and any fault.
  void start(const Wrench& base_now) noexcept {
    gravity_ = base_now;
    integral_.fill(0.0);
    faulted_ = !finite(base_now);
  }

  /// One control period: commands for the valves. Units: [rad], [rad], the base wrench, [counts]
  BaseSensorStatus step(const std::array<double, N>& q_d, const std::array<double, N>& q, const Wrench& base,
                        std::array<double, N>& command) noexcept {
    if (!faulted_) {
      bool ok = finite(base);
      for (std::size_t i = 0; i < static_cast<std::size_t>(N); ++i) ok = ok && std::isfinite(q_d[i]) && std::isfinite(q[i]);
      if (ok) {
        est_.estimate(q, base - gravity_, tau_est_);
        std::array<double, N> next_integral = integral_, next = command;
        for (std::size_t i = 0; i < static_cast<std::size_t>(N); ++i) {
          // Each product checked before its clamp: a clamp would hide an overflow.
          const double tau_des = g_.K_p[i] * (q_d[i] - q[i]);
          const double integral = integral_[i] + g_.K_int[i] * (tau_des - tau_est_[i]) * T_;
          const double v = g_.K_ff[i] * tau_des;
          ok = ok && std::isfinite(integral) && std::isfinite(v);
          next_integral[i] = std::clamp(integral, -g_.integral_limit_counts, g_.integral_limit_counts);
          next[i] = std::clamp(v + next_integral[i], -g_.output_limit_counts, g_.output_limit_counts);
        }
        if (ok) {
          integral_ = next_integral;
          command = next;
          return BaseSensorStatus::kOk;
        }
      }
      faulted_ = true;
    }
    command.fill(0.0);
    return BaseSensorStatus::kFault;
  }

  bool faulted() const noexcept { return faulted_; }

  const std::array<double, N>& torque_estimate() const noexcept { return tau_est_; }
  /// Each joint's integral term. Unit: [counts]
  const std::array<double, N>& integral() const noexcept { return integral_; }

 private:
  BaseSensorEstimator<N> est_;
  BaseSensorGains<N> g_;
  double T_;
  Wrench gravity_;
  std::array<double, N> integral_{};
  std::array<double, N> tau_est_{};
  bool faulted_ = false;

  static bool finite(const Wrench& w) noexcept { return w.force.allFinite() && w.moment.allFinite(); }
};

}  // namespace loopsmith::runtime
