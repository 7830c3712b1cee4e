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
//
// On an interval, Descartes' rule on the Vincent-Collins-Akritas transform bounds the roots
// there; computed with a rounding bound on each coefficient (a coefficient of no certain sign
// makes the answer "unknown"), and sharpened: where the coefficients change sign only because
// of a complex pair near the axis, covering each coefficient of the wrong sign by its neighbours
// (weighted AM-GM) proves the polynomial keeps its sign. The peak sensitivity's certificate
// (lti/margins.hpp) is made of these.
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
/// of (|a_k| / a_n)^(1/(n-k)), with a_n made positive, its logs bounded from the coefficients'
/// bits: at most 6 % above it); 0 when there is none.
double positive_root_bound(std::span<const double> ascending);

std::vector<double> positive_real_roots(const Polynomial& p);

/// Descartes' bound on the number of real roots in the open interval (a, b), 0 <= a < b <= inf:
/// the sign changes of (1 + t)^n p((a + b t)/(1 + t)), or of p(a + t) for b = inf (the
/// Vincent-Collins-Akritas test). 0 means no root there, 1 exactly one; more is an upper bound
/// of the same parity. The transformed coefficients carry a bound on their rounding: -1 when one
/// of them is too small for its sign to be certain. `magnitude`, when given, bounds each input
/// coefficient's size before a cancellation that made it (|a_k| + mu |b_k| for a - mu b), so its
/// rounding error counts too.
int descartes_bound(std::span<const double> ascending, double a, double b, std::span<const double> magnitude = {});

/// descartes_bound, sharpened where it is even: 0 also when the transformed coefficients change
/// sign but each one of the other sign than the end ones is covered by its neighbours (weighted
/// AM-GM), on their rounding bounds, so that p certainly has no root in (lo, hi). An odd answer
/// means a root is certainly there. Degree up to 47 (-1 above, as for an uncertain sign).
int certified_root_bound(std::span<const double> ascending, double lo, double hi, std::span<const double> magnitude = {});

/// The root of p in (lo, hi) where p(lo) and p(hi) have opposite signs, to full precision or to
/// the relative accuracy rel_tol when that is larger (a root where p changes sign, if the bracket
/// holds several).
double bracketed_root(std::span<const double> ascending, double lo, double hi, double rel_tol = 0.0);

}  // namespace loopsmith::lti
