// One way to run NLopt in the library (private to lib/src).
//
// NLopt calls its objective through C and swallows whatever the objective throws into a generic
// "nlopt failure"; a caller that then treats failures as stops hides a real error (a bad input
// found inside the objective, an allocation failure). Here every callback runs guarded: an
// exception is kept, the optimizer stopped, and the exception rethrown by minimize(). NLopt's
// own ends (a round-off limit, a method that gives up) are results, never exceptions, so that the
// best point found stays usable.
#pragma once

#include <nlopt.hpp>

#include <cmath>
#include <exception>
#include <functional>
#include <stdexcept>
#include <utility>
#include <vector>

namespace loopsmith::detail {

class NloptProblem {
 public:
  NloptProblem(nlopt::algorithm algorithm, unsigned dimensions) : opt_(algorithm, dimensions) {}
  NloptProblem(const NloptProblem&) = delete;
  NloptProblem& operator=(const NloptProblem&) = delete;

  /// The optimizer, for bounds, tolerances and budgets.
  nlopt::opt& opt() { return opt_; }

  /// f(x) to minimize; x has the problem's dimension.
  void set_objective(std::function<double(const double* x)> f) {
    objective_ = std::move(f);
    opt_.set_min_objective(&NloptProblem::objective_trampoline, this);
  }

  /// tol.size() inequality constraints c_i(x) <= 0, written into c.
  void add_constraints(std::function<void(const double* x, double* c)> g, const std::vector<double>& tol) {
    constraints_ = std::move(g);
    opt_.add_inequality_mconstraint(&NloptProblem::constraints_trampoline, this, tol);
  }

  /// Minimizes from x (updated to the best point NLopt returns); rethrows what a callback threw.
  nlopt::result minimize(std::vector<double>& x, double& f) {
    error_ = nullptr;
    nlopt::result r = nlopt::FAILURE;
    try {
      r = opt_.optimize(x, f);
    } catch (const nlopt::roundoff_limited&) {
      r = nlopt::ROUNDOFF_LIMITED;
    } catch (const nlopt::forced_stop&) {
      r = nlopt::FORCED_STOP;
    } catch (const std::invalid_argument&) {
      throw;  // NLopt was called wrongly: a bug, not an outcome
    } catch (const std::runtime_error&) {
      r = nlopt::FAILURE;  // the method gave up
    }
    if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
    return r;
  }

 private:
  static double objective_trampoline(unsigned, const double* x, double*, void* data) {
    auto* self = static_cast<NloptProblem*>(data);
    try {
      return self->objective_(x);
    } catch (...) {
      self->keep_error();
      return HUGE_VAL;
    }
  }
  static void constraints_trampoline(unsigned m, double* c, unsigned, const double* x, double*, void* data) {
    auto* self = static_cast<NloptProblem*>(data);
    try {
      self->constraints_(x, c);
    } catch (...) {
      for (unsigned i = 0; i < m; ++i) c[i] = HUGE_VAL;
      self->keep_error();
    }
  }
  void keep_error() noexcept {
    if (!error_) error_ = std::current_exception();
    opt_.force_stop();
  }

  nlopt::opt opt_;
  std::function<double(const double*)> objective_;
  std::function<void(const double*, double*)> constraints_;
  std::exception_ptr error_;
};

}  // namespace loopsmith::detail
