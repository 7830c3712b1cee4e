// The figures of a paper-form plant K / (a s^3 + b s^2 + s), by hand (tests only): what a fit of
// a log made from it must find.
#pragma once

#include <cmath>

#include "loopsmith/lti/transfer_function.hpp"

namespace loopsmith::test {

struct PlantTruth {
  double K, wn, zeta;
};

/// wn = 1/sqrt(a), zeta = b / (2 sqrt(a)), after dividing by the s coefficient.
inline PlantTruth plant_truth(const lti::TransferFunction& p) {
  const double a = p.den()[3] / p.den()[1], b = p.den()[2] / p.den()[1];
  return {p.num()[0] / p.den()[1], 1.0 / std::sqrt(a), b / (2.0 * std::sqrt(a))};
}

}  // namespace loopsmith::test
