#include "loopsmith/ident/fit.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cassert>
#include <ceres/ceres.h>
#include <cmath>
#include <fmt/format.h>
#include <glog/logging.h>
#include <limits>
#include <numbers>

#include "loopsmith/error.hpp"
#include "loopsmith/ident/frf.hpp"
#include "loopsmith/ident/hydraulic_fit.hpp"
#include "loopsmith/ident/rig_sim.hpp"
#include "loopsmith/io/frf_csv.hpp"
#include "loopsmith/io/log_csv.hpp"
#include "loopsmith/lti/discretize.hpp"
#include "detail/dense.hpp"
#include "ident/fit_support.hpp"
#include "ident/friction_bootstrap.hpp"

namespace loopsmith::ident {

namespace dense = ::loopsmith::detail::dense;

using model::FrequencyResponse;
using model::Signals;
using model::PlantFit;

namespace fit_support {

int parameter_count(const ModelStructure& m) { return m.zeros + 1 + m.poles; }

void check_structure(const ModelStructure& m) {
  if (m.zeros < 0 || m.poles < 1 || m.integrators < 0 || m.zeros > 8 || m.poles > 8 || m.integrators > 2)
    throw UsageError(fmt::format("model structure: `ModelStructure::zeros` {} in 0..8, `ModelStructure::poles` {} in "
                                 "1..8, `ModelStructure::integrators` {} in 0..2",
                                 m.zeros, m.poles, m.integrators));
  if (m.zeros >= m.poles + m.integrators)
    throw UsageError(fmt::format("model structure: {} zeros over {} poles is not strictly proper", m.zeros,
                                 m.poles + m.integrators));
}

}  // namespace fit_support

using namespace fit_support;

namespace {

using cd = std::complex<double>;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// D(s) = a_n s^n + ... + a_1 s + 1, descending.
lti::Polynomial d_of(const ModelStructure& m, const double* theta) {
  std::vector<double> d(theta + m.zeros + 1, theta + m.zeros + 1 + m.poles);
  d.push_back(1.0);
  return lti::Polynomial::from_descending(d);
}

cd ipow(cd s, int k) {
  cd r = 1.0;
  for (int i = 0; i < k; ++i) r *= s;
  return r;
}

}  // namespace

namespace fit_support {

void take_time_domain_parameters(PlantFit& fit, const ModelStructure& m, const std::vector<double>& q, const Eigen::MatrixXd& cov) {
  const int p = parameter_count(m);
  fit.theta.assign(q.begin(), q.begin() + p);
  fit.theta_stddev.clear();
  for (int j = 0; j < p; ++j) fit.theta_stddev.push_back(std::sqrt(std::max(cov(j, j), 0.0)));
  fit.theta_covariance.clear();
  for (int j = 0; j < p; ++j)
    for (int k = 0; k < p; ++k) fit.theta_covariance.push_back(0.5 * (cov(j, k) + cov(k, j)));
  fit.bias_counts = q[static_cast<std::size_t>(p)];
  fit.bias_stddev = std::sqrt(std::max(cov(p, p), 0.0));
  fit.y0_rad = q[static_cast<std::size_t>(p) + 1];
  fit.y0_stddev = std::sqrt(std::max(cov(p + 1, p + 1), 0.0));
  fill_derived(fit, m);
  derived_stddev(fit, m, cov);
}

double nrmse_fit_percent(const std::vector<const Signals*>& logs, double sse) {
  double ss = 0.0;
  for (const Signals* l : logs) {
    double mean = 0.0;
    for (const double y : l->y) mean += y;
    mean /= static_cast<double>(l->y.size());
    for (const double y : l->y) ss += (y - mean) * (y - mean);
  }
  return ss > 0.0 ? 100.0 * (1.0 - std::sqrt(sse / ss)) : kNaN;
}

double point_weight(const FrequencyResponse& f, std::size_t i) {
  if (!f.log_stddev.empty()) return 1.0 / std::max(f.log_stddev[i], 1e-9);
  const double g = std::clamp(f.coherence[i], 1e-6, 1.0 - 1e-9);
  return std::sqrt(g / (1.0 - g));
}

bool finite_all(const std::vector<double>& v) {
  return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}

bool usable(const ModelStructure& m, const std::vector<double>& theta) {
  return finite_all(theta) && theta[static_cast<std::size_t>(m.zeros + 1)] != 0.0 && theta[0] != 0.0;
}

bool log_complex_residuals(const FrequencyResponse& f, const std::vector<std::complex<double>>& model,
                           const std::vector<double>& weight, double* residuals) {
  for (std::size_t i = 0; i < model.size(); ++i) {
    const cd q = model[i] / f.h[i];
    if (!(std::abs(q) > 0.0) || !std::isfinite(q.real()) || !std::isfinite(q.imag())) return false;
    residuals[2 * i] = weight[i] * std::log(std::abs(q));
    residuals[2 * i + 1] = weight[i] * std::arg(q);
  }
  return true;
}

void fill_derived(PlantFit& f, const ModelStructure& m) {
  f.tf = model_of(m, f.theta);
  // K of K/s (...): a velocity gain only where there is exactly one integrator (none: a static
  // gain, two: an acceleration gain, neither is this figure); NaN otherwise, null in JSON.
  f.velocity_gain = m.integrators == 1 ? f.theta[static_cast<std::size_t>(m.zeros)] : kNaN;
  // wn, zeta: the complex pair of lowest natural frequency, the joint's dominant mode. (The
  // pair of largest imaginary part was taken before: with --poles 4 on a third-order joint the
  // fit's spurious pair at 1160 rad/s, past Nyquist, hid the mode at 36.6 rad/s.)
  f.wn_rad_s = f.zeta = kNaN;
  for (const cd p : d_of(m, f.theta.data()).roots())
    if (p.imag() > 0.0 && !(std::abs(p) >= f.wn_rad_s)) {
      f.wn_rad_s = std::abs(p);
      f.zeta = -p.real() / std::abs(p);
    }
}

// Delta-method standard deviations of K, wn, zeta from the covariance of theta.
void derived_stddev(PlantFit& f, const ModelStructure& m, const Eigen::MatrixXd& cov) {
  const int p = parameter_count(m);
  Eigen::MatrixXd G(3, p);
  for (int j = 0; j < p; ++j) {
    const double h = 1e-6 * std::max(std::abs(f.theta[static_cast<std::size_t>(j)]), 1e-12);
    PlantFit a = f, b = f;
    a.theta[static_cast<std::size_t>(j)] += h;
    b.theta[static_cast<std::size_t>(j)] -= h;
    fill_derived(a, m);
    fill_derived(b, m);
    G(0, j) = (a.velocity_gain - b.velocity_gain) / (2 * h);
    G(1, j) = (a.wn_rad_s - b.wn_rad_s) / (2 * h);
    G(2, j) = (a.zeta - b.zeta) / (2 * h);
  }
  const Eigen::MatrixXd C = G * cov.topLeftCorner(p, p) * G.transpose();
  f.velocity_gain_stddev = std::isnan(f.velocity_gain) ? kNaN : std::sqrt(std::max(C(0, 0), 0.0));
  f.wn_stddev = std::isnan(f.wn_rad_s) ? kNaN : std::sqrt(std::max(C(1, 1), 0.0));
  f.zeta_stddev = std::isnan(f.zeta) ? kNaN : std::sqrt(std::max(C(2, 2), 0.0));
}

// cov = s^2 (J^T J)^-1 from the problem's Jacobian at its current point.
// rows: the number of data residuals (the compressed time-domain problem has fewer).
Eigen::MatrixXd covariance(ceres::Problem& problem, int params, int rows, double* sigma2_out) {
  double cost = 0.0;
  ceres::CRSMatrix J;
  std::vector<double> residuals;
  problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, &residuals, nullptr, &J);
  Eigen::MatrixXd JtJ = Eigen::MatrixXd::Zero(params, params);
  for (int r = 0; r < J.num_rows; ++r) {
    const int a = J.rows[static_cast<std::size_t>(r)], b = J.rows[static_cast<std::size_t>(r) + 1];
    for (int i = a; i < b; ++i)
      for (int k = a; k < b; ++k)
        JtJ(J.cols[static_cast<std::size_t>(i)], J.cols[static_cast<std::size_t>(k)]) +=
            J.values[static_cast<std::size_t>(i)] * J.values[static_cast<std::size_t>(k)];
  }
  const double dof = std::max(1, rows - params);
  const double sigma2 = 2.0 * cost / dof;
  if (sigma2_out) *sigma2_out = sigma2;
  // Pseudo-inverse: a parameter the data do not determine gets a huge, not a NaN, variance.
  return dense::scaled_pseudo_inverse(JtJ, sigma2, 1e-15);
}

double centre_logs(const std::vector<const Signals*>& logs, const std::vector<double>& e, double* y0, double sign) {
  std::size_t row = 0;
  double v = 0.0;
  for (std::size_t l = 0; l < logs.size(); ++l) {
    const std::size_t n = logs[l]->y.size();
    double mean = 0.0;
    for (std::size_t k = row; k < row + n; ++k) mean += e[k];
    mean /= static_cast<double>(n);
    for (std::size_t k = row; k < row + n; ++k) v += (e[k] - mean) * (e[k] - mean);
    y0[l] += sign * mean;
    row += n;
  }
  return v;
}

double correlation_time(const std::vector<const Signals*>& logs, const std::vector<double>& r) {
  double tau = 1.0;
  std::size_t row = 0;
  for (const Signals* l : logs) {
    const std::size_t n = l->y.size();
    const double* e = r.data() + row;
    double c0 = 0.0;
    for (std::size_t k = 0; k < n; ++k) c0 += e[k] * e[k];
    double t = 1.0;
    for (std::size_t lag = 1; lag < n / 4 && c0 > 0.0; ++lag) {
      double c = 0.0;
      for (std::size_t k = lag; k < n; ++k) c += e[k] * e[k - lag];
      if (c <= 0.0) break;
      t += 2.0 * c / c0;
    }
    tau = std::max(tau, t);
    row += n;
  }
  return tau;
}

ceres::Solver::Options solver_options(int max_iterations) {
  // Ceres reports through glog whatever logging_type says ("Terminating: Residual and Jacobian
  // evaluation failed." when a trial step leaves the stable region): the fit reports its own
  // outcome, so below FATAL nothing of glog's reaches the tool's stderr.
  static const bool quiet = [] {
    FLAGS_minloglevel = google::GLOG_FATAL;
    return true;
  }();
  (void)quiet;
  ceres::Solver::Options so;
  so.minimizer_type = ceres::TRUST_REGION;
  so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = max_iterations;
  so.function_tolerance = 1e-12;
  so.parameter_tolerance = 1e-12;
  so.gradient_tolerance = 1e-16;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  so.num_threads = 1;
  return so;
}

// Converged, with a stable D; message otherwise.
void judge(PlantFit& f, const ModelStructure& m, const ceres::Solver::Summary& s) {
  f.iterations = static_cast<int>(s.iterations.size()) - 1;
  f.converged = s.termination_type == ceres::CONVERGENCE;
  f.message = f.converged ? "converged" : fmt::format("did not converge: {}", s.message);
  if (!finite_all(f.theta)) {
    f.converged = false;
    f.message = "the parameters are not finite";
    return;
  }
  for (const cd p : d_of(m, f.theta.data()).roots())
    if (!(p.real() < 0.0)) {
      f.converged = false;
      f.message = fmt::format("the fitted model is not stable: pole at {:.6g}{:+.6g}j besides the integrators",
                              p.real(), p.imag());
      return;
    }
}

}  // namespace fit_support

namespace {

// --- frequency domain -----------------------------------------------------------------------

std::vector<double> levy_sk(const FrequencyResponse& f, const ModelStructure& m, double T, int iterations) {
  const int p = parameter_count(m);
  const auto N = static_cast<Eigen::Index>(f.w_rad_s.size());
  std::vector<double> theta(static_cast<std::size_t>(p), 0.0);
  Eigen::MatrixXd A(2 * N, p);
  Eigen::VectorXd rhs(2 * N);
  std::vector<cd> dprev(static_cast<std::size_t>(N), 1.0);
  for (int it = 0; it <= iterations; ++it) {
    for (Eigen::Index i = 0; i < N; ++i) {
      const double w = f.w_rad_s[static_cast<std::size_t>(i)];
      const cd s(0.0, w);
      const cd H = f.h[static_cast<std::size_t>(i)] * (T > 0 ? std::exp(cd(0.0, 0.5 * w * T)) : cd(1.0));
      const cd sI = ipow(s, m.integrators);
      const double wgt = point_weight(f, static_cast<std::size_t>(i)) /
                         std::abs(H * sI * dprev[static_cast<std::size_t>(i)]);
      for (int j = 0; j <= m.zeros; ++j) {
        const cd c = ipow(s, m.zeros - j) * wgt;
        A(2 * i, j) = c.real();
        A(2 * i + 1, j) = c.imag();
      }
      for (int k = 0; k < m.poles; ++k) {  // a_{n-k}
        const cd c = -H * sI * ipow(s, m.poles - k) * wgt;
        A(2 * i, m.zeros + 1 + k) = c.real();
        A(2 * i + 1, m.zeros + 1 + k) = c.imag();
      }
      const cd r = H * sI * wgt;
      rhs(2 * i) = r.real();
      rhs(2 * i + 1) = r.imag();
    }
    Eigen::VectorXd scale = A.colwise().norm().transpose();
    for (Eigen::Index j = 0; j < p; ++j)
      if (!(scale[j] > 0.0)) scale[j] = 1.0;
    const Eigen::VectorXd x = dense::least_squares(A * scale.cwiseInverse().asDiagonal(), rhs);
    std::vector<double> next(static_cast<std::size_t>(p));
    double change = 0.0;
    for (int j = 0; j < p; ++j) {
      next[static_cast<std::size_t>(j)] = x[j] / scale[j];
      change = std::max(change, std::abs(next[static_cast<std::size_t>(j)] - theta[static_cast<std::size_t>(j)]) /
                                    std::max(std::abs(next[static_cast<std::size_t>(j)]), 1e-300));
    }
    theta = next;
    if (!finite_all(theta)) break;
    const lti::Polynomial D = d_of(m, theta.data());
    for (Eigen::Index i = 0; i < N; ++i) dprev[static_cast<std::size_t>(i)] = D(cd(0.0, f.w_rad_s[static_cast<std::size_t>(i)]));
    if (it > 0 && change < 1e-12) break;
  }
  return theta;
}

struct LogComplexError {
  const FrequencyResponse* f;
  ModelStructure m;
  double fs;
  std::vector<double> weight;
  bool operator()(double const* const* params, double* residuals) const {
    const std::vector<double> theta(params[0], params[0] + parameter_count(m));
    if (!usable(m, theta)) return false;
    return log_complex_residuals(*f, model_response(model_of(m, theta), f->w_rad_s, fs), weight, residuals);
  }
};

// --- time domain ----------------------------------------------------------------------------

// Rows of the output-error Jacobian arrive in blocks and are folded into R (P x P, upper) and
// c = Q^T r by Householder QR of [R c; J_b r_b]: the least-squares problem min |r + J dx| is
// min |c + R dx| + |e|^2 with e^2 = |r|^2 - |c|^2, whatever the number of rows. Numerically
// the QR of J itself, in O(N P^2) time and O(P^2) memory.
class CompressedRows {
 public:
  explicit CompressedRows(int P) : P_(P), M_(Eigen::MatrixXd::Zero(P + kBlock, P + 1)) {}
  static constexpr int kBlock = 2048;
  void add(const double* jac_row, double r) {
    for (int j = 0; j < P_; ++j) M_(P_ + fill_, j) = jac_row[j];
    M_(P_ + fill_, P_) = r;
    rr_ += r * r;
    if (++fill_ == kBlock) flush();
  }
  void flush() {
    if (fill_ == 0) return;
    const int rows = P_ + fill_;
    Eigen::HouseholderQR<Eigen::MatrixXd> qr(M_.topRows(rows));
    const Eigen::MatrixXd Rn = qr.matrixQR().topRows(std::min(rows, P_ + 1)).triangularView<Eigen::Upper>();
    M_.setZero();
    M_.topRows(P_) = Rn.topRows(P_);
    fill_ = 0;
  }
  /// [c; e] and [R; 0], row-major P+1 x P.
  void emit(double* residuals, double* jacobian) {
    flush();
    double cc = 0.0;
    for (int i = 0; i < P_; ++i) {
      residuals[i] = M_(i, P_);
      cc += residuals[i] * residuals[i];
      for (int j = 0; j < P_; ++j) jacobian[i * P_ + j] = M_(i, j);
    }
    residuals[P_] = std::sqrt(std::max(rr_ - cc, 0.0));
    for (int j = 0; j < P_; ++j) jacobian[P_ * P_ + j] = 0.0;
  }

 private:
  int P_;
  Eigen::MatrixXd M_;
  int fill_ = 0;
  double rr_ = 0.0;
};

// Output error of the ZOH model driven by the logged command. Ceres sees the compressed
// residual [c; e] of P + 1 entries (CompressedRows): the same cost, the same gradient J^T r and
// the same Gauss-Newton model as the N residuals, so Levenberg-Marquardt takes the same steps,
// without an N x P Jacobian (3.6 million rows for an hour at 1 kHz). A cost-only evaluation
// returns [0; |r|].
class OutputError final : public ceres::CostFunction {
 public:
  OutputError(const Signals& s, const ModelStructure& m, double T, bool deadzone)
      : s_(s), m_(m), T_(T), deadzone_(deadzone), p_(parameter_count(m)), P_(p_ + 2 + (deadzone ? 1 : 0)) {
    set_num_residuals(P_ + 1);
    mutable_parameter_block_sizes()->push_back(P_);
    n_ = m.poles + m.integrators;
  }
  int parameters() const { return P_; }

  bool Evaluate(double const* const* params, double* residuals, double** jacobians) const override {
    double* J = jacobians ? jacobians[0] : nullptr;
    if (!J) {
      double rr = 0.0;
      if (!pass(params[0], false, [&](const double*, double r) { rr += r * r; })) return false;
      std::fill(residuals, residuals + P_, 0.0);
      residuals[P_] = std::sqrt(rr);
      return std::isfinite(rr);
    }
    CompressedRows acc(P_);
    if (!pass(params[0], true, [&](const double* row, double r) { acc.add(row, r); })) return false;
    acc.emit(residuals, J);
    return std::all_of(residuals, residuals + P_ + 1, [](double v) { return std::isfinite(v); });
  }

  /// One pass over the log: sink(jacobian row or nullptr, residual) for each sample.
  template <class Sink>
  bool pass(const double* q, bool jacobian, Sink&& sink) const {
    std::vector<double> theta(q, q + p_);
    if (!usable(m_, theta)) return false;
    const auto d = lti::zoh_state_space(model_of(m_, theta), T_);
    if (d.Phi.rows() != n_ || !d.Phi.allFinite() || !d.Gamma.allFinite()) return false;
    Derivatives dd;
    if (jacobian) {
      for (int j = 0; j < p_; ++j) {
        const double h = 1e-6 * std::max(std::abs(theta[static_cast<std::size_t>(j)]), 1e-300);
        auto tp = theta, tm = theta;
        tp[static_cast<std::size_t>(j)] += h;
        tm[static_cast<std::size_t>(j)] -= h;
        const auto a = lti::zoh_state_space(model_of(m_, tp), T_);
        const auto b = lti::zoh_state_space(model_of(m_, tm), T_);
        if (a.Phi.rows() != n_ || b.Phi.rows() != n_) return false;
        dd.Phi.push_back((a.Phi - b.Phi) / (2 * h));
        dd.Gamma.push_back((a.Gamma - b.Gamma) / (2 * h));
        dd.C.push_back((a.C - b.C) / (2 * h));
      }
    }
    const double bias = q[p_], y0 = q[p_ + 1], dz = deadzone_ ? q[p_ + 2] : 0.0;
    switch (n_) {
      case 1: return run<1>(d, dd, jacobian, bias, y0, dz, sink);
      case 2: return run<2>(d, dd, jacobian, bias, y0, dz, sink);
      case 3: return run<3>(d, dd, jacobian, bias, y0, dz, sink);
      case 4: return run<4>(d, dd, jacobian, bias, y0, dz, sink);
      default: return run<Eigen::Dynamic>(d, dd, jacobian, bias, y0, dz, sink);
    }
  }

 private:
  struct Derivatives {
    std::vector<Eigen::MatrixXd> Phi;
    std::vector<Eigen::VectorXd> Gamma;
    std::vector<Eigen::RowVectorXd> C;
  };

  template <int NX, class Sink>
  bool run(const lti::DiscreteStateSpace& d, const Derivatives& dd, bool jacobian, double bias, double y0, double dz,
           Sink& sink) const {
    using Mat = Eigen::Matrix<double, NX, NX>;
    using Vec = Eigen::Matrix<double, NX, 1>;
    using Row = Eigen::Matrix<double, 1, NX>;
    const Mat Phi = d.Phi;
    const Vec Gamma = d.Gamma;
    const Row C = d.C;
    std::vector<Mat> dP(dd.Phi.begin(), dd.Phi.end());
    std::vector<Vec> dG(dd.Gamma.begin(), dd.Gamma.end());
    std::vector<Row> dC(dd.C.begin(), dd.C.end());
    const Vec zero = Vec::Zero(n_);
    Vec x = zero;
    // Sensitivities of x: the plant parameters, the bias, the deadzone.
    std::vector<Vec> S(jacobian ? static_cast<std::size_t>(p_ + 1 + (deadzone_ ? 1 : 0)) : 0, zero);
    std::vector<double> row(static_cast<std::size_t>(P_));
    const std::size_t N = s_.t.size();
    bool finite = true;
    for (std::size_t k = 0; k < N; ++k) {
      const double r = y0 + C.dot(x) - s_.y[k];
      const double sv = s_.u[k] + bias;
      const double v = deadzone(sv, dz);
      if (jacobian) {
        for (int j = 0; j < p_; ++j)
          row[static_cast<std::size_t>(j)] = dC[static_cast<std::size_t>(j)].dot(x) + C.dot(S[static_cast<std::size_t>(j)]);
        row[static_cast<std::size_t>(p_)] = C.dot(S[static_cast<std::size_t>(p_)]);
        row[static_cast<std::size_t>(p_) + 1] = 1.0;
        if (deadzone_) row[static_cast<std::size_t>(p_) + 2] = C.dot(S[static_cast<std::size_t>(p_) + 1]);
        sink(row.data(), r);
        const bool active = std::abs(sv) > dz;
        for (int j = 0; j < p_; ++j) {
          Vec& Sj = S[static_cast<std::size_t>(j)];
          Sj = (Phi * Sj + dP[static_cast<std::size_t>(j)] * x + dG[static_cast<std::size_t>(j)] * v).eval();
        }
        Vec& Sb = S[static_cast<std::size_t>(p_)];
        Sb = (Phi * Sb + Gamma * (active ? 1.0 : 0.0)).eval();
        if (deadzone_) {
          Vec& Sd = S[static_cast<std::size_t>(p_) + 1];
          Sd = (Phi * Sd - Gamma * (active ? (sv > 0 ? 1.0 : -1.0) : 0.0)).eval();
        }
      } else {
        sink(nullptr, r);
      }
      x = (Phi * x + Gamma * v).eval();
      if ((k & 4095) == 0 && !std::isfinite(r)) finite = false;
    }
    return finite && x.allFinite();
  }

  const Signals& s_;
  ModelStructure m_;
  double T_;
  bool deadzone_;
  int p_, P_;
  Eigen::Index n_ = 0;
};

}  // namespace

lti::TransferFunction model_of(const ModelStructure& m, const std::vector<double>& theta) {
  std::vector<double> num(theta.begin(), theta.begin() + m.zeros + 1);
  std::vector<double> den(theta.begin() + m.zeros + 1, theta.begin() + m.zeros + 1 + m.poles);
  den.push_back(1.0);
  for (int i = 0; i < m.integrators; ++i) den.push_back(0.0);
  return {lti::Polynomial::from_descending(num), lti::Polynomial::from_descending(den)};
}

std::vector<cd> model_response(const lti::TransferFunction& g, const std::vector<double>& w, double fs) {
  std::vector<cd> out(w.size());
  if (fs <= 0.0) {
    for (std::size_t i = 0; i < w.size(); ++i) out[i] = g.at(w[i]);
    return out;
  }
  const double T = 1.0 / fs;
  const auto d = lti::zoh_state_space(g, T);
  const Eigen::Index n = d.Phi.rows();
  const Eigen::MatrixXcd Phi = d.Phi.cast<cd>();
  const Eigen::VectorXcd Gamma = d.Gamma.cast<cd>();
  const Eigen::RowVectorXcd C = d.C.cast<cd>();
  for (std::size_t i = 0; i < w.size(); ++i) {
    const cd z = std::exp(cd(0.0, w[i] * T));
    const Eigen::MatrixXcd M = z * Eigen::MatrixXcd::Identity(n, n) - Phi;
    out[i] = (C * M.partialPivLu().solve(Gamma))(0) + d.D;
  }
  return out;
}

void score(PlantFit& fit, const FrequencyResponse& f, double fs) {
  // RMS weighted like the fit (1 / var ln H): points buried in noise do not dominate.
  const auto resp = model_response(fit.tf, f.w_rad_s, fs);
  const auto dead = motionless_points(f);
  double m2 = 0, p2 = 0, wsum = 0;
  for (std::size_t i = 0; i < resp.size(); ++i) {
    if (std::binary_search(dead.begin(), dead.end(), i)) continue;  // (no information there)
    const cd q = resp[i] / f.h[i];
    const double w = std::pow(point_weight(f, i), 2);
    m2 += w * std::pow(20.0 * std::log10(std::abs(q)), 2);
    p2 += w * std::pow(std::arg(q) * 180.0 / std::numbers::pi, 2);
    wsum += w;
  }
  fit.mag_error_db = wsum > 0 ? std::sqrt(m2 / wsum) : kNaN;
  fit.phase_error_deg = wsum > 0 ? std::sqrt(p2 / wsum) : kNaN;
}

namespace fit_support {
// f without its motionless points (ident::motionless_points): they carry no information, and
// their H = 0 or unbounded scatter would make the fit's weights NaN.
FrequencyResponse informative(const FrequencyResponse& f) {
  const auto dead = motionless_points(f);
  if (dead.empty()) return f;
  FrequencyResponse g = f;
  auto keep = [&](auto& v) {
    if (v.size() != f.w_rad_s.size()) return;
    std::size_t j = 0, d = 0;
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (d < dead.size() && dead[d] == i) {
        ++d;
        continue;
      }
      v[j++] = v[i];
    }
    v.resize(j);
  };
  keep(g.w_rad_s);
  keep(g.h);
  keep(g.coherence);
  keep(g.log_stddev);
  keep(g.noise_db);
  keep(g.distortion_db);
  keep(g.distortion_floor_db);
  keep(g.level);
  keep(g.command_amplitude);
  return g;
}
}  // namespace fit_support

PlantFit fit_frequency_response(const FrequencyResponse& all, const FitOptions& o) {
  const FrequencyResponse f = informative(all);
  check_structure(o.structure);
  const ModelStructure& m = o.structure;
  const int p = parameter_count(m);
  if (static_cast<int>(f.w_rad_s.size()) * 2 < p + 1)
    throw UsageError(fmt::format("{} frequency points cannot determine {} parameters", f.w_rad_s.size(), p));
  const double T = o.sample_rate_hz > 0 ? 1.0 / o.sample_rate_hz : 0.0;
  PlantFit fit;
  fit.domain = "frequency";
  fit.points = static_cast<int>(f.w_rad_s.size());
  fit.nrmse_fit_percent = kNaN;
  fit.bias_counts = fit.y0_rad = fit.deadzone_counts = kNaN;
  fit.bias_stddev = fit.y0_stddev = fit.deadzone_stddev = kNaN;
  for (int j = 0; j <= m.zeros; ++j) fit.names.push_back(fmt::format("b{}", j));
  for (int k = m.poles; k >= 1; --k) fit.names.push_back(fmt::format("a{}", k));
  fit.theta = levy_sk(f, m, T, o.sk_iterations);
  if (!usable(m, fit.theta)) {
    fit.converged = false;
    fit.message = "the linear start (Levy / Sanathanan-Koerner) failed: the data do not determine the structure";
    fit.theta_stddev.assign(fit.theta.size(), kNaN);
    for (auto& v : fit.theta)
      if (!std::isfinite(v)) v = 0.0;
    return fit;
  }
  auto* functor = new LogComplexError{&f, m, o.sample_rate_hz, {}};
  for (std::size_t i = 0; i < f.w_rad_s.size(); ++i) functor->weight.push_back(point_weight(f, i));
  auto* cost = new ceres::DynamicNumericDiffCostFunction<LogComplexError, ceres::CENTRAL>(functor);
  cost->AddParameterBlock(p);
  cost->SetNumResiduals(static_cast<int>(2 * f.w_rad_s.size()));
  ceres::Problem problem;
  problem.AddResidualBlock(cost, nullptr, fit.theta.data());
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options(o.max_iterations), &problem, &summary);
  judge(fit, m, summary);
  const Eigen::MatrixXd cov = covariance(problem, p, static_cast<int>(2 * f.w_rad_s.size()), nullptr);
  for (int j = 0; j < p; ++j) fit.theta_stddev.push_back(std::sqrt(std::max(cov(j, j), 0.0)));
  fit.theta_covariance.clear();
  for (int j = 0; j < p; ++j)
    for (int k = 0; k < p; ++k) fit.theta_covariance.push_back(0.5 * (cov(j, k) + cov(k, j)));
  fill_derived(fit, m);
  derived_stddev(fit, m, cov);
  score(fit, f, o.sample_rate_hz);
  return fit;
}

PlantFit fit_time_domain(const Signals& s, const PlantFit& start, const FitOptions& o) {
  check_structure(o.structure);
  const ModelStructure& m = o.structure;
  const int p = parameter_count(m);
  assert(static_cast<int>(start.theta.size()) == p);
  PlantFit fit = start;
  fit.domain = "time";
  fit.points = static_cast<int>(s.t.size());
  auto* cost = new OutputError(s, m, s.sample_time_s, o.deadzone);
  const int P = p + 2 + (o.deadzone ? 1 : 0);
  std::vector<double> q(fit.theta);
  q.push_back(0.0);  // bias
  q.push_back(0.0);  // y0
  if (o.deadzone) q.push_back(0.0);
  {
    // Bias and y0 enter linearly (no deadzone): least squares for them first.
    Eigen::Matrix2d G = Eigen::Matrix2d::Zero();
    Eigen::Vector2d g = Eigen::Vector2d::Zero();
    const bool ok = cost->pass(q.data(), true, [&](const double* row, double r) {
      const Eigen::Vector2d a(row[p], 1.0);
      G += a * a.transpose();
      g -= a * r;
    });
    const Eigen::Vector2d x = G.ldlt().solve(g);
    if (ok && x.allFinite()) {
      q[static_cast<std::size_t>(p)] = x[0];
      q[static_cast<std::size_t>(p) + 1] = x[1];
    }
  }
  ceres::Problem problem;
  problem.AddResidualBlock(cost, nullptr, q.data());
  if (o.deadzone) problem.SetParameterLowerBound(q.data(), P - 1, 0.0);
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options(o.max_iterations), &problem, &summary);
  fit.theta.assign(q.begin(), q.begin() + p);
  judge(fit, m, summary);
  double sigma2 = 0.0;
  const Eigen::MatrixXd cov = covariance(problem, P, static_cast<int>(s.t.size()), &sigma2);
  take_time_domain_parameters(fit, m, q, cov);
  if (o.deadzone) {
    fit.deadzone_counts = q[static_cast<std::size_t>(p) + 2];
    fit.deadzone_stddev = std::sqrt(std::max(cov(p + 2, p + 2), 0.0));
  }
  // NRMSE fit: sigma2 (N - P) = |y - y_m|^2.
  fit.nrmse_fit_percent = nrmse_fit_percent({&s}, sigma2 * std::max<double>(1.0, static_cast<double>(s.y.size()) - P));
  return fit;
}

void PlantFitJob::validate() const {
  check_structure(fit.structure);
  if (method != "auto" && method != "stepped" && method != "welch")
    throw UsageError(fmt::format("`PlantFitJob::method` {}: use auto, stepped or welch", method));
  if (fit.max_iterations < 1 || fit.max_iterations > 100000)
    throw UsageError(fmt::format("`FitOptions::max_iterations` {} must be in 1..100000", fit.max_iterations));
  if (!(sample_rate_hz >= 0.0 && std::isfinite(sample_rate_hz)))
    throw UsageError(fmt::format("`PlantFitJob::sample_rate_hz` {} must be a positive number of Hz", sample_rate_hz));
  if (!(dac_limit_counts > 0.0)) throw UsageError("`PlantFitJob::dac_limit_counts` must be positive");
  if (frf_columns.given()) {
    frf_columns.validate();
    if (!(sample_rate_hz > 0.0) && !continuous)
      throw UsageError("an analyser's frequency response carries no sample rate: give the rate of the loop it was "
                       "measured on (`PlantFitJob::sample_rate_hz`), or fit the continuous model (`PlantFitJob::continuous`)");
    if (fit.deadzone) throw UsageError("`FitOptions::deadzone` needs a log, not a frequency response");
    if (fit.friction) throw UsageError("`FitOptions::friction` needs a log, not a frequency response");
    if (fit.hydraulic) throw UsageError("`FitOptions::hydraulic` needs a log, not a frequency response");
  }
  if (fit.hydraulic && (fit.structure.zeros != 0 || fit.structure.poles != 2 || fit.structure.integrators != 1))
    throw UsageError("`FitOptions::hydraulic`: the hydraulic joint's linearization is K / (a s^3 + b s^2 + s), not with "
                     "another structure");
  if (friction_bootstrap != 0 && !fit.friction)
    throw UsageError("`PlantFitJob::friction_bootstrap` is the friction fit's standard deviations: with `FitOptions::friction`");
  if (friction_bootstrap == 0 && bootstrap_seed != 1)
    throw UsageError("`PlantFitJob::bootstrap_seed` is the bootstrap's: with `PlantFitJob::friction_bootstrap`");
  if (friction_bootstrap != 0 && (friction_bootstrap < 8 || friction_bootstrap > 1000))
    throw UsageError(fmt::format("`PlantFitJob::friction_bootstrap` {} must be 8 to 1000 refits (a spread of fewer is "
                                 "off by a quarter and more; 0: none)",
                                 friction_bootstrap));
  if (fit.hydraulic && (fit.deadzone || fit.friction))
    throw UsageError(fmt::format("`FitOptions::hydraulic` with `FitOptions::{}`: the hydraulic joint carries its own "
                                 "friction and valve",
                                 fit.deadzone ? "deadzone" : "friction"));
  if (fit.hydraulic && (frequency_only || continuous))
    throw UsageError(fmt::format("`FitOptions::hydraulic` fits the joint in the time domain: not with `PlantFitJob::{}`",
                                 frequency_only ? "frequency_only" : "continuous"));
  if (fit.friction && fit.deadzone) throw UsageError("`FitOptions::friction` with `FitOptions::deadzone`: fit one nonlinearity at a time");
  if (fit.friction && (frequency_only || continuous))
    throw UsageError(fmt::format("`FitOptions::friction` fits the sampled model in the time domain: not with `PlantFitJob::{}`",
                                 frequency_only ? "frequency_only" : "continuous"));
}

model::FittedPlant fit_plant(const model::LogTable& table, const std::string& text, const std::string& name,
                             const PlantFitJob& job) {
  job.validate();
  model::FittedPlant p;
  p.name = name;
  p.source = table.source;
  FitOptions fo = job.fit;
  if (job.frf_columns.given()) {
    p.frf = io::parse_named_frf(table, job.frf_columns);
    p.sample_rate_hz = job.continuous ? 0.0 : job.sample_rate_hz;
    p.frf.sample_rate_hz = p.sample_rate_hz;
    io::check_below_nyquist(p.frf, table);
    fo.sample_rate_hz = p.sample_rate_hz;
    p.fit = fit_frequency_response(p.frf, fo);
    return p;
  }
  if (io::is_frf_table(table, job.columns.input)) {
    if (fo.deadzone || fo.friction || fo.hydraulic)
      throw UsageError(fmt::format("{}: `FitOptions::{}` needs a log, not a frequency response", table.source,
                                   fo.deadzone ? "deadzone" : fo.friction ? "friction" : "hydraulic"));
    p.frf = io::parse_frf_csv(table, text);
    p.sample_rate_hz = job.continuous ? 0.0 : job.sample_rate_hz > 0 ? job.sample_rate_hz : p.frf.sample_rate_hz;
    fo.sample_rate_hz = p.sample_rate_hz;
    p.fit = fit_frequency_response(p.frf, fo);
    return p;
  }
  return fit_plant_logs({&table}, name, job);
}

model::FittedPlant fit_plant_logs(const std::vector<const model::LogTable*>& tables, const std::string& name,
                                  const PlantFitJob& job) {
  job.validate();
  if (tables.empty()) throw UsageError("fit_plant_logs: no log");
  if (tables.size() > 1 && !job.fit.friction && !job.fit.hydraulic)
    throw UsageError("several logs fitted as one plant need `FitOptions::friction` or `FitOptions::hydraulic` (the "
                     "linear fits take one log each)");
  std::vector<model::Signals> logs;
  for (const model::LogTable* t : tables) logs.push_back(io::load_signals(*t, job.columns, job.dac_limit_counts));
  model::FittedPlant p;
  p.name = name;
  p.source = tables[0]->source;
  for (std::size_t i = 1; i < tables.size(); ++i) p.source += ", " + tables[i]->source;
  FitOptions fo = job.fit;
  const model::Signals& s = logs[0];
  for (const auto& l : logs) p.clipped_fraction = std::max(p.clipped_fraction, l.clipped_fraction);
  p.frf = analyze_log(s, job.method);
  p.sample_rate_hz = job.continuous ? 0.0 : 1.0 / s.sample_time_s;
  fo.sample_rate_hz = p.sample_rate_hz;
  p.fit = fit_frequency_response(p.frf, fo);
  if (!job.frequency_only && p.fit.converged) {
    if (job.continuous)
      throw UsageError("`PlantFitJob::continuous` fits a frequency response only: add `PlantFitJob::frequency_only`");
    const model::PlantFit frequency = p.fit;
    p.fit = fit_time_domain(s, p.fit, fo);
    std::vector<const model::Signals*> all;
    for (const auto& l : logs) all.push_back(&l);
    if (fo.friction && p.fit.converged) p.fit = fit_time_domain_friction(all, p.fit, fo);
    if (fo.friction && p.fit.converged && p.fit.friction && job.friction_bootstrap > 0) {
      // The chain above on logs the rig would record of the fitted joint.
      const auto refit = [&](const std::vector<model::Signals>& replicate) {
        model::PlantFit f = fit_frequency_response(analyze_log(replicate[0], job.method), fo);
        if (f.converged) f = fit_time_domain(replicate[0], f, fo);
        if (!f.converged) return f;
        std::vector<const model::Signals*> ptrs;
        for (const auto& l : replicate) ptrs.push_back(&l);
        return fit_time_domain_friction(ptrs, f, fo);
      };
      friction_detail::bootstrap_friction(p.fit, logs, job.friction_bootstrap, job.bootstrap_seed, refit);
    }
    if (fo.hydraulic) {
      // From the linear time-domain fit, or where torque friction took its resonance away (10 % of
      // the capacity: the joint sticks at every reversal) the frequency-domain one's.
      const auto resonant = [](const model::PlantFit& f) { return f.wn_rad_s > 0.0 && f.zeta > 0.0 && f.zeta < 1.0; };
      p.fit = fit_hydraulic_joint(all, resonant(p.fit) ? p.fit : frequency, fo);
    }
    score(p.fit, p.frf, p.sample_rate_hz);
  }
  return p;
}

}  // namespace loopsmith::ident
