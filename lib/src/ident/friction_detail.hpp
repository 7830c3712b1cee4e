// The friction fit's smooth model, open to its tests (private to lib/src): its analytic Jacobian
// is checked there against differences of its residuals.
#pragma once

#include <vector>

#include "loopsmith/ident/fit.hpp"
#include "loopsmith/model/signals.hpp"

namespace loopsmith::ident::friction_detail {

/// The residuals y_m - y of the smooth model (each breakaway's jump spread over one sample) at
/// q = [theta, bias, y0 a log, ln d, ln b], and with `jacobian` its Jacobian, rows x q.size(),
/// row-major. False where the model cannot be simulated.
bool smooth_model(const std::vector<const model::Signals*>& logs, const ModelStructure& m, const std::vector<double>& q,
                  std::vector<double>& residuals, std::vector<double>* jacobian);

}  // namespace loopsmith::ident::friction_detail
