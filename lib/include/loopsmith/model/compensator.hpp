// A continuous compensator Gc(s), in either of the two forms a compensator file gives it
// (loopsmith-files(5)):
//   - the paper's form, [HDTS] Eq. 1 as we read it (the transcription garbles it):
//       Gc(s) = gain * prod_i (s/z_i + 1) / prod_j (s/p_j + 1) + ki / s,
//     whose Eq. 1 instance is gain 10000, zeros {0.2}, poles {0.06, 15}, ki 100 (rad/s);
//   - num / den in descending powers of s.
// Read by io/compensator_file.hpp; discretized for the loop by model/discrete_compensator.hpp.
#pragma once

#include <string>
#include <vector>

#include "loopsmith/lti/transfer_function.hpp"

namespace loopsmith::model {

struct Compensator {
  enum class Form { kPaper, kPolynomial };
  Form form = Form::kPaper;
  std::string name;                 ///< optional `name`
  double gain = 0.0;                ///< paper form: DC gain of the lead-lag part. Unit: [counts/rad]
  std::vector<double> zeros_rad_s;  ///< paper form: lead corner frequencies. Unit: [rad/s]
  std::vector<double> poles_rad_s;  ///< paper form: lag corner frequencies. Unit: [rad/s]
  double ki = 0.0;                  ///< paper form: parallel integral gain. Unit: [counts/(rad s)]
  lti::TransferFunction tf;         ///< Gc(s), either form
  /// `delay_s`: the command leaves this late (a controller's latency), Gc(s) e^{-s delay}. In a
  /// sampled loop it delays the held command, as a plant's delay_s does; a gain file's loop has
  /// none (what runs there is [joint.runtime] compute_delay_samples). Unit: [s]
  double delay_s = 0.0;
  int line = 0;                     ///< line of the [compensator] header in its file

  /// The DC gain of the lead-lag part (the stiffness requirement of [HDTS] section 4 step 1):
  /// `gain` in the paper's form, the static gain of num/den otherwise.
  double lead_lag_dc_gain() const { return form == Form::kPaper ? gain : tf.static_gain(); }
};

}  // namespace loopsmith::model
