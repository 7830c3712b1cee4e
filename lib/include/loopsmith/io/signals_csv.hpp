// The CSV files of an identification test (loopsmith-files(5)): the excitation a rig plays
// (`sweep plan`: t, u or r, and the step frequency of a stepped sine) and the log a rehearsal
// writes (`sweep sim`: t, u, y, and r closed loop), each with `#` comment lines first.
#pragma once

#include <string>
#include <vector>

#include "loopsmith/model/signals.hpp"

namespace loopsmith::io {

/// Where an excitation comes from, for its comment lines.
struct ExcitationProvenance {
  std::string kind;              ///< "stepped" or "chirp"
  int steps = 0;                 ///< stepped: how many frequencies
  double w_min_rad_s = 0.0;      ///< Unit: [rad/s]
  double w_max_rad_s = 0.0;      ///< Unit: [rad/s]
  double sample_rate_hz = 0.0;   ///< Unit: [Hz]
  bool reference = false;        ///< the column is r [rad] (a closed-loop test), else u [counts]
  std::string made_by;           ///< the command line that wrote it
  std::vector<double> levels;    ///< stepped: the sweep's amplitudes when repeated at several
};

/// The excitation with its comment lines (kind, band, rate, length, column, the command line).
std::string format_excitation_csv(const model::Excitation& e, const ExcitationProvenance& p);

/// Where a rig log comes from, for its comment lines.
struct RigLogProvenance {
  std::string plant;             ///< the simulated plant's name
  std::string plant_file;        ///< its plant set
  double sample_rate_hz = 0.0;   ///< Unit: [Hz]
  std::string made_by;           ///< the command line that wrote it
  std::string rig;               ///< the rig when it is not the plant itself (a comment line)
};

std::string format_rig_log_csv(const model::RigLog& log, const RigLogProvenance& p);

}  // namespace loopsmith::io
