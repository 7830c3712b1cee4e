// Positive real roots of a real polynomial, without an eigenvalue solver.
//
// The crossover conditions of a loop (|L(jw)| = 1, Im L(jw) = 0, d|1+L|^2/dw = 0) are
// polynomials in x = w^2 of low degree, and only their positive real roots matter. They are
// isolated here by the critical points of the polynomial (the positive roots of its derivative,
// found the same way, recursively): between two consecutive critical points the polynomial is
// monotonic, so a sign change brackets exactly one root, which a safeguarded Newton iteration
// finds to full precision. Descartes' rule of signs answers the common cases (no sign change:
// no positive root; one: exactly one) before any recursion. The variable is scaled so that the
// coefficients are balanced, which keeps polynomials with coefficients from 1e-12 to 1e12
// well conditioned. Polynomial::roots() (companion matrix) is the independent cross-check.
#pragma once

#include <span>
#include <vector>

#include "loopsmith/lti/polynomial.hpp"

namespace loopsmith::lti {

/// Positive real roots (x > 0) of sum_k a[k] x^k, ascending, into out (capacity >= degree).
/// Returns how many were found; they are written in increasing order. A double root (a
/// tangency) is reported once. Roots at x = 0 are not reported.
int positive_real_roots(std::span<const double> ascending, std::span<double> out);

std::vector<double> positive_real_roots(const Polynomial& p);

}  // namespace loopsmith::lti
