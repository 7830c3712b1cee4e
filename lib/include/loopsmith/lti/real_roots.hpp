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

/// The same, only the roots in (0, x_max).
int positive_real_roots(std::span<const double> ascending, std::span<double> out, double x_max);

/// An upper bound on the positive real roots (Kioustelidis: 2 max over negative coefficients
/// of (|a_k| / a_n)^(1/(n-k)), with a_n made positive); 0 when there is none.
double positive_root_bound(std::span<const double> ascending);

std::vector<double> positive_real_roots(const Polynomial& p);

/// Descartes' bound on the number of real roots in the open interval (a, b), 0 <= a < b: the
/// sign changes of (1 + t)^n p((a + b t)/(1 + t)) (the Vincent-Collins-Akritas test). 0 means
/// no root there, 1 exactly one; more is an upper bound of the same parity.
int descartes_bound(std::span<const double> ascending, double a, double b);

/// The root of p in (lo, hi) where p(lo) and p(hi) have opposite signs, to full precision (a
/// root where p changes sign, if the bracket holds several).
double bracketed_root(std::span<const double> ascending, double lo, double hi);

}  // namespace loopsmith::lti
