// Servo gain files: what design-comp writes and servo-run runs (loopsmith-files(5)). A gain
// file is a compensator file that also holds, per joint, the discrete form the loop runs, the
// runtime settings, and the record of the design (plant set, specs, the margins it achieved),
// so that it explains itself. Read and written by io/gain_file.hpp.
#pragma once

#include <string>
#include <vector>

#include "loopsmith/runtime/hardware.hpp"
#include "loopsmith/model/compensator.hpp"
#include "loopsmith/model/discrete_compensator.hpp"
#include "loopsmith/runtime/executive.hpp"
#include "loopsmith/runtime/servo_config.hpp"

namespace loopsmith::model {

/// One plant's figures for a loop as it runs (a design's record, a synthesis's evaluation).
struct PlantFigures {
  std::string name;
  double gain_margin_db = 0.0;          ///< Unit: [dB]
  double phase_margin_deg = 0.0;        ///< Unit: [deg]
  double ms_db = 0.0;                   ///< peak sensitivity. Unit: [dB]
  double w_gain_crossover_rad_s = 0.0;  ///< Unit: [rad/s]
  double drive_peak_counts = 0.0;       ///< [HDTS] Eq. 2's peak. Unit: [counts]
  bool closed_loop_stable = false;
};

/// The record of a design, kept in the gain file beside what it produced.
struct DesignRecord {
  std::string plant_set;                      ///< the file the design was checked on
  double stiffness_counts_per_rad = 0.0;      ///< DC gain required. Unit: [counts/rad]
  double gm_min_db = 0.0;                     ///< Unit: [dB]
  double pm_min_deg = 0.0;                    ///< Unit: [deg]
  double theta_max_rad = 0.0;                 ///< drive bound's reference step. Unit: [rad]
  double drive_limit_counts = 0.0;            ///< Unit: [counts]
  std::string objective;                      ///< "crossover", "ms", "limit-cycle", or "given" (--from)
  double discretization_max_gain_db = 0.0;    ///< discrete against continuous, to a fifth of Nyquist. Unit: [dB]
  double discretization_max_phase_deg = 0.0;  ///< ... Unit: [deg]
  double discretization_nyquist_gain_excess_db = 0.0;  ///< to Nyquist: most the gain rises above the continuous. Unit: [dB]
  double discretization_nyquist_phase_deg = 0.0;        ///< to Nyquist: largest phase error. Unit: [deg]
  std::vector<PlantFigures> plants;           ///< the sampled loop's figures, per plant
};

struct GainFileJoint {
  std::string name;
  double sample_rate_hz = 120.0;               ///< Unit: [Hz]
  Compensator compensator;                     ///< the continuous design
  DiscreteCompensator discrete;                ///< what the loop runs
  double output_limit_counts = runtime::kDacMaxCounts;  ///< Unit: [counts]
  double integral_limit_counts = 1000.0;       ///< Unit: [counts]
  double integral_sign_change_factor = 0.0;    ///< the integral is multiplied by this when the error changes sign
  /// The command computed from sample k is applied at k + this (0 or 1: the computation takes a
  /// period). servo-run holds it that long; every checking tool puts z^-this into the loop.
  int compute_delay_samples = 0;
  /// The joint's DAC: whole counts in [-2^(dac_bits-1), 2^(dac_bits-1) - 1] (12 bits: +-2048).
  int dac_bits = runtime::kDacBitsDefault;
  /// DAC counts per unit of the compensator's output (the unit of the plant's input: counts when
  /// 1, volts for a plant identified in rad/V). The loop runs the compensator times this, so the
  /// limits are in counts.
  double counts_per_unit = 1.0;
  /// 0: the I/O gives the joint's angle in radians; else the resolver's raw counts (0 ..
  /// 2^resolver_bits - 1, wrapping each turn), unwrapped by the loop (runtime/hardware.hpp).
  int resolver_bits = 0;
  double position_min_rad = -3.2;  ///< a measurement below is a fault. Unit: [rad]
  double position_max_rad = 3.2;   ///< a measurement above is a fault. Unit: [rad]
  DesignRecord design;
  int line = 0;                                ///< line of the [[joint]] header in its file
};

struct GainFile {
  std::vector<GainFileJoint> joints;
  /// [arm] fault_policy: what a joint's fault stops (the whole arm unless the file says otherwise).
  runtime::FaultPolicy fault_policy = runtime::FaultPolicy::kArm;
  /// [arm] base_sensor_gains: a base-sensor gain file (its path as written, relative to this
  /// file's folder) whose three joints run in the same loop after the servo joints; empty: none.
  std::string base_sensor_gains;
  int base_sensor_gains_line = 0;
  /// The joint of that name, or nullptr.
  const GainFileJoint* find(const std::string& name) const;
};

/// The runtime's plain struct for one joint: the discrete compensator times counts_per_unit
/// (the first section's numerator and ki scaled), the limits as they are.
runtime::ServoCompConfig servo_config(const GainFileJoint& j);
/// The joint's anti-windup and command limit in its compensator's output unit (the counts over
/// counts_per_unit), for a model of the loop that runs [joint.discrete].
ServoRules servo_rules(const GainFileJoint& j);
/// How the loop meets the joint's hardware (range, resolver, computation delay).
runtime::JointLoopConfig loop_config(const GainFileJoint& j);

}  // namespace loopsmith::model
