// Nonlinear elements and their describing functions N(A): the first harmonic of the element's
// periodic output for the input x = A sin(theta), over A (Gelb and Vander Velde; Merritt).
//
// An element is a state machine over a continuous input: step(s, x) moves the input from s.x
// to x (a monotonic move) and returns the new state. State.mode names the smooth branch the
// output is on (stuck, sliding up, saturated, ...); the output is a smooth function of x on a
// branch and may jump or kink where the branch changes. The numeric describing function uses
// exactly that: it marches one period, locates every change of branch by bisection, and
// integrates each smooth piece by Gauss-Legendre quadrature, so it is accurate to about 1e-12
// for any element, a user's included. Elements with a closed form also give it.
//
// Stick-slip friction with compliance (Merritt's joint friction through drive-train
// compliance): the load is tied to the actuator by a spring k; friction holds it while the
// spring force is within the breakaway force F_s and lets it slide at the Coulomb force F_c.
// Load mass neglected. With x the actuator-side position, y the joint position, d = F_c / k the
// Coulomb deflection and r = F_s / F_c >= 1: stuck, y holds until |x - y| exceeds r d; then y
// jumps to x -+ d and follows x at that deflection while x keeps moving the same way. At r = 1
// it is backlash of total width 2d.
//
// Its describing function, derived here (not from a table): over the rising half-period,
// x = A sin(theta) from theta = -pi/2, the load sits at y = -A + d until x - y = r d, that is at
// sin(theta_1) = s_1 = -1 + (1 + r) d / A, then y = x - d; the falling half is the mirror image.
// With beta = d / A, integrating y sin and y cos over the two pieces:
//   Re N = (2/pi) [ (1 - 2 beta) cos(theta_1) + pi/4 - theta_1/2 + sin(2 theta_1)/4 ]
//   Im N = (2/pi) [ 2 beta s_1 - (1 + s_1)^2 / 2 ]
// for (1 + r) beta < 2; below that amplitude the load never breaks free and N = 0. At r = 1,
// s_1 = 2 beta - 1 and this is the backlash describing function (a test checks both ways).
#pragma once

#include <complex>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace loopsmith::model {

struct ElementState {
  double x = 0.0;  ///< the input at this state
  double y = 0.0;  ///< the output
  int mode = 0;    ///< the smooth branch the output is on
};

class Nonlinearity {
 public:
  virtual ~Nonlinearity() = default;
  virtual std::string name() const = 0;
  /// A state at rest at input x, as if x had been approached from below (rising).
  virtual ElementState rest(double x) const = 0;
  /// The state after the input moves monotonically from s.x to x.
  virtual ElementState step(const ElementState& s, double x) const = 0;
  /// The closed-form describing function, when there is one.
  virtual std::optional<std::complex<double>> analytic_df(double A) const { (void)A; return std::nullopt; }
  /// The smallest amplitude with a nonzero first harmonic (0 if every A > 0 has one).
  virtual double threshold() const { return 0.0; }
  /// The amplitude of the output for input amplitude A (half its peak-to-peak), periodic state.
  virtual double output_amplitude(double A) const;
  /// Whether the output is the joint's position (the load moved through a compliance: stick-slip,
  /// backlash), so that its amplitude is the joint's. A relay's or a saturation's output is a
  /// level, not where the joint is.
  virtual bool output_is_joint() const { return false; }
};

/// N(A): the analytic form when the element has one, else the numeric one.
std::complex<double> describing_function(const Nonlinearity& e, double A);
/// N(A) by quadrature of the element's periodic response (see above), whatever the element.
std::complex<double> numeric_describing_function(const Nonlinearity& e, double A);

/// Ideal relay, output +-M.
std::unique_ptr<Nonlinearity> make_relay(double M);
/// Relay with hysteresis: +-M, switching at x = +-h.
std::unique_ptr<Nonlinearity> make_hysteresis_relay(double M, double h);
/// Unit-slope deadzone of half-width delta.
std::unique_ptr<Nonlinearity> make_deadzone(double delta);
/// Unit-slope saturation at +-a.
std::unique_ptr<Nonlinearity> make_saturation(double a);
/// Backlash of half-width b (total width 2b), unit slope.
std::unique_ptr<Nonlinearity> make_backlash(double b);
/// Stick-slip friction with compliance: Coulomb deflection d, stiction ratio r >= 1.
std::unique_ptr<Nonlinearity> make_stick_slip(double d, double r);
/// The machine of make_stick_slip, stepped without a virtual call (the friction fit steps it
/// millions of times a second). Coulomb deflection d, stiction ratio r >= 1.
struct StickSlipLaw {
  double d = 0.0, r = 1.0;
  /// Nonlinearity::step of the stick-slip element.
  ElementState step(const ElementState& s, double x) const {
    ElementState n = s;
    n.x = x;
    if (s.mode == 1) {
      if (x >= s.x) {
        n.y = x - d;
        return n;
      }
      n.mode = 0;  // reversal: the load sticks where it is
    } else if (s.mode == -1) {
      if (x <= s.x) {
        n.y = x + d;
        return n;
      }
      n.mode = 0;
    }
    // Stuck: break free beyond r d.
    const double e = x - n.y;
    if (e > r * d) {
      n.mode = 1;
      n.y = x - d;
    } else if (e < -r * d) {
      n.mode = -1;
      n.y = x + d;
    }
    return n;
  }
};

/// The cubic Hermite through p0 at 0 and p1 at 1 with end slopes v0, v1 (per stretch), at th.
inline double hermite_at(double th, double p0, double p1, double v0, double v1) {
  const double th2 = th * th, th3 = th2 * th;
  return (2 * th3 - 3 * th2 + 1) * p0 + (th3 - 2 * th2 + th) * v0 + (-2 * th3 + 3 * th2) * p1 + (th3 - th2) * v1;
}
/// Where that cubic's monotone pieces end: its turning points in (0, 1), ascending, then 1.
/// Returns how many (1 to 3).
int hermite_turning_pieces(double p0, double p1, double v0, double v1, double ends[3]);
inline int hermite_pieces(double p0, double p1, double v0, double v1, double ends[3]) {
  // The slope a t^2 + b t + c keeps its sign on [0, 1] when it has one sign at both ends and its
  // vertex lies outside: most stretches, without the square root.
  const double a = 6 * p0 + 3 * v0 - 6 * p1 + 3 * v1, b = -6 * p0 - 4 * v0 + 6 * p1 - 2 * v1, c = v0;
  const double end = a + b + c;
  if ((c > 0.0 && end > 0.0) || (c < 0.0 && end < 0.0)) {
    const double twice_vertex = a != 0.0 ? -b / a : -1.0;  // 2 t*
    if (!(twice_vertex > 0.0 && twice_vertex < 2.0)) {
      ends[0] = 1.0;
      return 1;
    }
  }
  return hermite_turning_pieces(p0, p1, v0, v1, ends);
}

/// The element along a stretch of its input's continuous path, the cubic Hermite through the
/// stretch's end values p0, p1 and end slopes v0, v1 (per stretch, not per second): the cubic cut
/// at its turning points into monotone moves (each one Nonlinearity::step), so that a slip stops
/// where the input turns, not at the stretch's end. Returns the state at p1.
ElementState follow_hermite(const Nonlinearity& element, ElementState s, double p0, double p1, double v0, double v1);

/// A user's memoryless odd element, piecewise linear through (x_i, y_i), x_i > 0 increasing,
/// through the origin and continued with the last slope.
std::unique_ptr<Nonlinearity> make_piecewise_linear(std::vector<std::pair<double, double>> points);

}  // namespace loopsmith::model
