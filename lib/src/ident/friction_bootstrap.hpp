// The friction fit's standard deviations by parametric bootstrap (PlantFitJob::friction_bootstrap;
// private to lib/src: fit.cpp runs it after the fit, its tests call it).
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "loopsmith/model/plant_fit.hpp"
#include "loopsmith/model/signals.hpp"

namespace loopsmith::ident::friction_detail {

/// Refits `fit` (a friction fit of open-loop `logs`) `replicates` times on logs the rig would
/// record of the fitted joint, and puts their spread in fit's standard deviations (theta's
/// covariance, the bias's, K's, wn's, zeta's, d's and r's) and fit.bootstrap. `refit` is the
/// chain that made `fit` (the linear fits on the first log, the friction on all). Throws
/// NumericalError where more than a tenth of the refits fail (the fit is not repeatable on logs
/// like these), UsageError on a closed-loop log.
void bootstrap_friction(model::PlantFit& fit, const std::vector<model::Signals>& logs, int replicates, std::uint64_t seed,
                        const std::function<model::PlantFit(const std::vector<model::Signals>&)>& refit);

}  // namespace loopsmith::ident::friction_detail
