// The rig's instruments around a joint, as a swept-sine test records it: what `sweep sim` plays
// through a model of the joint, whichever model that is (ident/rig_sim.hpp: a plant and its
// friction element; sim/hydraulic_joint.hpp: the valve, oil and friction of a hydraulic joint).
//
// Each sample k, with the joint at y[k]:
//   measured   y_m[k] = q round((y[k] + n[k]) / q)        resolver quantum q, noise n ~ N(0, s^2)
//   command    u[k]   = clip(round(e[k]))                  open loop: the excitation e in counts
//              u[k]   = clip(round(kp (r[k] - y_m[k])))    closed loop: the excitation is r [rad]
//   valve      v[k]   = dz(u[k] + bias)                    dz(s) = sign(s) max(|s| - d, 0)
// and the joint holds v[k] for the period. clip is the DAC range [-2048, 2047]
// (runtime::dac_output). The log holds t, u, y_m (and r in closed loop). The noise comes from a
// seeded generator: the same seed gives the same log.
#pragma once

#include <cstdint>
#include <vector>

#include "loopsmith/model/signals.hpp"

namespace loopsmith::model {

struct RigInstruments {
  double sample_rate_hz = 120.0;                 ///< Unit: [Hz]
  double bias_counts = 0.0;                      ///< valve null bias. Unit: [counts]
  double deadzone_counts = 0.0;                  ///< valve overlap, half width. Unit: [counts]
  double resolver_count_rad = 0.0;               ///< 0: no quantization. Unit: [rad]
  double noise_rad = 0.0;                        ///< position noise standard deviation. Unit: [rad]
  double kp_counts_per_rad = 0.0;                ///< > 0: closed loop, excitation is r. Unit: [counts/rad]
  std::uint64_t seed = 1;                        ///< noise generator seed
  /// Throws UsageError on a rate that is not a positive number, a negative or non-finite
  /// deadzone, quantum, noise or gain, a non-finite bias.
  void validate() const;
};

/// A joint the rig drives.
class RigJoint {
 public:
  virtual ~RigJoint() = default;
  /// Where the joint is now. Unit: [rad]
  virtual double position() const = 0;
  /// Holds the valve command v for one period of the rig. Unit: [counts]
  virtual void hold(double v_counts) = 0;
};

/// The test the rig records of `joint` under the excitation (the header's loop).
RigLog run_rig(RigJoint& joint, const std::vector<double>& excitation, const RigInstruments& o);

/// The valve overlap above.
inline double deadzone(double s, double d) { return s > d ? s - d : s < -d ? s + d : 0.0; }

}  // namespace loopsmith::model
