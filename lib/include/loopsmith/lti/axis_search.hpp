// Certified searches along the imaginary axis of a factored loop (lti/zpk.hpp): every point
// where |L(jy)| = 1, every point where L(jy) is real and negative, and the minimum of
// |1 + L(jy)| (weighted), never read off a grid.
//
// Each search bisects the axis (geometrically in y) and prunes an interval when the enclosure
// of the function over it (AxisLoop's ranges: exact per factor, summed) excludes the value
// sought; an interval on which the derivative's enclosure excludes 0 is monotone and holds at
// most one root per level, which a safeguarded Newton iteration finds to full precision. Below
// y_lo = 1e-9 of the smallest root modulus and above y_hi = 1e9 of the largest, L is within
// 1e-8 of its asymptotes K (jy)^nu and k (jy)^mu and the searches finish in closed form. The
// axis is cut at roots on it (where L is singular or vanishes). With a continuous delay the
// phase falls without end: negative real points are then sought only where |L| can reach
// exp(log_mag_floor), and at most max_points of them.
//
// The minimum of |1 + L| (peak sensitivity) and of |1 + L| / |W| (the drive bound, W the
// compensator) is found by branch and bound: an interval's lower bound is the distance from -1
// to the annular sector that encloses L over it, times the bound of 1/|W|; the search stops at a
// relative gap of 1e-6 and polishes every basin still open by golden section in ln y.
#pragma once

#include <vector>

#include "loopsmith/lti/zpk.hpp"

namespace loopsmith::lti {

struct AxisPoints {
  std::vector<double> y;   ///< increasing
  bool complete = true;    ///< false: an interval stayed ambiguous at the depth limit (a tangency)
  bool truncated = false;  ///< false: every point was found (true: max_points reached)
};

/// Every y > 0 where |L(jy)| = 1.
AxisPoints unit_gain_points(const AxisLoop& L);

/// Every y > 0 where arg L(jy) is an odd multiple of pi (L real and negative).
AxisPoints negative_real_points(const AxisLoop& L, double log_mag_floor = -1e300, int max_points = 100000);

struct AxisMinimum {
  double value = 0.0;        ///< the minimum
  double y = 0.0;            ///< where (y >= 0)
  bool at_infinity = false;  ///< the infimum is the limit y -> infinity
  bool complete = true;      ///< false: the iteration cap was reached first (value is an upper bound)
};

/// min over y >= 0 (and the limits) of |1 + L(jy)| / |W(jy)|; W null: 1.
AxisMinimum min_return_difference(const AxisLoop& L, const AxisLoop* W = nullptr);

/// The same minimum on a plain log grid of n points over [y0, y1] (a check, not a search).
double grid_min_return_difference(const AxisLoop& L, const AxisLoop* W, double y0, double y1, int n);

}  // namespace loopsmith::lti
