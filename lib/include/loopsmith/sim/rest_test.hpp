// Whether a joint oscillates at rest under a controller: the constraint every fine-motion
// controller is tuned against ([MFBS]'s PI is "75 % of the level causing structural oscillation").
#pragma once

#include "loopsmith/model/basesensor_gains.hpp"
#include "loopsmith/sim/fine_motion_setup.hpp"
#include "loopsmith/units.hpp"

namespace loopsmith::sim {

/// At rest: a step of `step_rad` on joints 2 and 3, then held. The motion after `settle_s`
/// (peak to peak of the true angles, largest joint) tells a joint that keeps oscillating from
/// one that has settled, stuck or not.
struct RestTest {
  double step_rad = 0.2 * kRadPerDeg;  ///< Unit: [rad]
  double settle_s = 4.0;    ///< Unit: [s]
  double window_s = 6.0;    ///< Unit: [s]
  double payload_n = 0.0;   ///< Unit: [N]
  /// Oscillating: peak to peak over the window above this (two resolver quanta). Unit: [rad]
  double threshold_rad = 2.0 * 0.087 * kRadPerDeg;
};

/// The joints' motion over the window, the largest joint's each.
struct RestMotion {
  double peak_to_peak_rad = 0.0;  ///< Unit: [rad]
  double reversals_per_s = 0.0;   ///< changes of the direction of motion. Unit: [1/s]
  double moving_fraction = 0.0;   ///< of the window's periods in which the joint slipped
};

RestMotion rest_motion(const FineMotionSetup& s, const model::PiGains& g, const RestTest& r = {});
RestMotion rest_motion(const FineMotionSetup& s, const model::BaseSensorTuning& g, const RestTest& r = {});

}  // namespace loopsmith::sim
