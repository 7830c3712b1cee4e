// Margins with error bars: a plant's coefficient uncertainty (model::PlantUncertainty, the
// covariance fit-plant writes) carried to the loop's figures (gain and phase margin, delay
// margin, peak sensitivity) by two methods that must agree where both apply:
//
//   first order: the figure's gradient in the coefficients at the nominal loop, through the
//     implicit-function theorem at its crossing. With g(w, theta) = ln L(jw; theta):
//       gain crossover (Re g = 0):   dw_c = -Re g_theta / Re g_w,   dPM = Im g_theta + Im g_w dw_c
//       phase crossover (Im g = -pi): dw_p = -Im g_theta / Im g_w,  dGM = -(20/ln 10)(Re g_theta + Re g_w dw_p)
//       delay margin PM/w_c:         dDM = dPM / w_c - PM dw_c / w_c^2
//       peak sensitivity (a minimum of |1 + L| over w, so dw drops out): dMs = -(20/ln 10) Re(L/(1+L) g_theta)
//     g_theta by central differences of the loop's response in each coefficient (1e-6 of its
//     scale; the loop rebuilt as it runs, sampled or continuous), g_w by central differences in w.
//     The interval is the figure -+ z sigma, sigma^2 = grad' C grad, z the normal quantile.
//   Monte Carlo: `samples` coefficient vectors drawn from N(theta, C) (seeded, each sample's
//     stream its own, so the cloud does not depend on the threads), each loop's margins computed
//     exactly, the interval the cloud's quantiles. A continuous, delay-free loop's samples take the
//     polynomial route (lti::polynomial_margins: its expanded coefficients, no roots, eigenvalues or
//     grid; ten times faster), checked against the factored route nichols takes (lti::margins) on
//     the nominal loop and on every 256th sample, where a disagreement is a NumericalError; others
//     take lti::margins of the loop as it runs.
//
// Where the cloud changes the loop's structure (a crossing appears or disappears, the closed
// loop goes unstable), the figure is not smooth across it: the event and its share of the cloud
// are reported, unstable samples count as failing every margin, and the first-order interval is
// not compared. Where both apply, their widths must agree within 10 %; a disagreement is reported,
// and a check takes the lower of the two lower bounds.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "loopsmith/analysis/drive.hpp"
#include "loopsmith/analysis/limit_cycle.hpp"
#include "loopsmith/analysis/nichols.hpp"
#include "loopsmith/analysis/qft.hpp"

namespace loopsmith::analysis {

struct UncertaintyOptions {
  double confidence = 0.95;  ///< the interval's probability, in (0, 1)
  long samples = 10000;      ///< Monte Carlo samples a plant
  std::uint64_t seed = 1;
  /// The Monte Carlo's fast route for continuous, delay-free loops (lti::polynomial_margins, checked
  /// against lti::margins on the nominal loop and every 256th sample); false: every sample through
  /// lti::margins, the reference the tests compare the fast route's cloud with.
  bool fast_route = true;
  /// analyze_uncertainty only: the first-order intervals alone, no cloud (each figure's cloud
  /// bounds set to the first order's, nothing compared, no event seen, `samples` 0). What the
  /// first order costs beside the plain margins (tests/bench/margins_bench.cpp); the tools always
  /// draw the cloud.
  bool first_order_only = false;
  /// Throws UsageError naming the field that breaks a rule.
  void validate() const;
};

/// The normal quantile z with P(|X| <= z) = confidence for a standard normal X.
double two_sided_z(double confidence);

struct FigureInterval {
  double value = 0.0;     ///< the nominal loop's
  double stddev = 0.0;    ///< first order
  double first_lo = 0.0, first_hi = 0.0;  ///< value -+ z stddev
  double mc_lo = 0.0, mc_hi = 0.0;        ///< the cloud's (1 - P)/2 and (1 + P)/2 quantiles
  bool compared = false;  ///< both methods applied (a smooth, finite figure)
  bool agree = true;      ///< with compared: the widths within 10 % of each other
  /// The lower bound a check uses: the lower of the two where compared, else the cloud's.
  double lower() const { return compared ? std::min(first_lo, mc_lo) : mc_lo; }
  double upper() const { return compared ? std::max(first_hi, mc_hi) : mc_hi; }
};

struct LoopUncertainty {
  std::string name;
  bool uncertain = false;   ///< the plant has an uncertainty; else the figures are exact
  std::string why_not;      ///< why it has none (a fitted set without covariance), or empty
  FigureInterval gm_db, pm_deg, dm_s, ms_db;
  long samples = 0;
  long unstable = 0;          ///< samples whose closed loop is unstable
  long crossings_changed = 0; ///< samples whose number of gain or phase crossings is not the nominal's
  long failed = 0;            ///< samples whose margins could not be computed (counted as failing)
  std::vector<std::string> events;  ///< "a second gain crossover in 3.1 % of the cloud", ...
  std::vector<double> gm_cloud, pm_cloud, ms_cloud;  ///< the samples' figures (for the probabilities)
};

struct UncertaintyResult {
  double confidence = 0.95;
  long samples = 0;
  std::vector<LoopUncertainty> loops;  ///< in the plants' order
};

/// The intervals of every plant's loop, the loop as analyze_nichols makes it (same options).
UncertaintyResult analyze_uncertainty(const std::vector<model::Plant>& plants, const lti::TransferFunction* compensator,
                                      const NicholsOptions& options, const UncertaintyOptions& uncertainty);

/// The probabilistic form of check_requirements: a loop fails when the requirement is outside
/// its interval's bound (a margin's lower, Ms's upper), each line giving the probability that
/// the requirement fails (the cloud's share); exact plants are checked as they are.
std::vector<std::string> check_requirements(const UncertaintyResult& result, const NicholsResult& nominal,
                                            const Requirements& req);

/// The drive peak of [HDTS] Eq. 2 (analysis/drive.hpp) with its interval: first order by the
/// envelope theorem at the peak (C does not depend on the plant: d ln peak = -Re(L/(1+L) g_theta)),
/// Monte Carlo by drive_peak on every sample.
struct DriveUncertainty {
  std::string name;
  bool uncertain = false;
  std::string why_not;
  FigureInterval peak_counts;
  long samples = 0, unstable = 0, failed = 0;
  std::vector<std::string> events;
  std::vector<double> cloud;  ///< the samples' peaks (an unstable sample's is +inf)
};

struct DriveUncertaintyResult {
  double confidence = 0.95;
  long samples = 0;
  std::vector<DriveUncertainty> plants;
};

DriveUncertaintyResult analyze_drive_uncertainty(const std::vector<model::Plant>& plants,
                                                 const lti::TransferFunction& compensator, const DriveOptions& options,
                                                 const UncertaintyOptions& uncertainty);

/// A plant fails when its peak's upper bound is over the limit (or, exact, the peak is), each
/// line with the probability that the peak is over it.
std::vector<std::string> check_drive(const DriveUncertaintyResult& result, const DriveResult& nominal);

/// The describing-function cycles of df-limitcycle with intervals of their amplitude (at the
/// element's input, what --require-max-amplitude checks): first order by the implicit-function
/// theorem on 1 + N(A) L(jw; theta) = 0 in (ln A, ln w); Monte Carlo by refining each sample's
/// cycle from the nominal one (refine_limit_cycle). A sample whose cycle does not converge (the
/// cycle disappears for part of the cloud) or whose Loeb stability flips is an event.
struct CycleUncertainty {
  std::size_t case_index = 0, cycle_index = 0;  ///< into LimitCycleAnalysis::cases and its cycles
  bool uncertain = false;
  std::string why_not;
  FigureInterval amplitude_rad;
  long samples = 0, lost = 0, stability_flipped = 0;
  std::vector<std::string> events;
  std::vector<double> cloud;  ///< the samples' amplitudes (a lost cycle's NaN)
};

struct CycleUncertaintyResult {
  double confidence = 0.95;
  long samples = 0;
  std::vector<CycleUncertainty> cycles;  ///< one per nominal cycle, in the analysis' order
};

/// nominal: analyze_limit_cycles of the same plants, compensator and options (each case knows its
/// plant and element).
CycleUncertaintyResult analyze_cycle_uncertainty(const std::vector<model::Plant>& plants, const model::Compensator& compensator,
                                                 const LimitCycleAnalysisOptions& options, const LimitCycleAnalysis& nominal,
                                                 const UncertaintyOptions& uncertainty);

/// A stable cycle fails when its amplitude's upper bound exceeds max_amplitude_rad, with the
/// probability of exceeding it; exact plants' cycles are checked as they are.
std::vector<std::string> check_limit_cycles(const CycleUncertaintyResult& result, const LimitCycleAnalysis& nominal,
                                            double max_amplitude_rad);

/// QFT templates from the identification (QftCloud): of each uncertain plant's `samples` draws
/// (seeded as the Monte Carlo's), the region of probability `confidence`: the draws whose
/// standardized distance |x|^2 (x = A^-1 (theta - theta0), chi-square with one degree a parameter)
/// is within the draws' confidence-quantile of it, a parameter ellipsoid that holds the true
/// coefficients with that probability; at each design frequency, the region's plants on the convex
/// hull of their template points (arg and dB of P relative to the nominal plant). A compensator that
/// meets a spec on the whole region meets it with at least that probability. Plants without
/// uncertainty add nothing. Each region plant is named "NAME (sample I)".
QftCloud qft_cloud(const std::vector<model::Plant>& plants, const QftOptions& qft, const UncertaintyOptions& uncertainty);

/// The plants a design against the same region is made on: each uncertain plant moved to the
/// region's ellipsoid (radius as qft_cloud's) at both ends of each principal axis of its
/// covariance, named "NAME (95 % region, axis 2-)". Plants without uncertainty add nothing.
std::vector<model::Plant> region_axis_plants(const std::vector<model::Plant>& plants, const UncertaintyOptions& uncertainty);

}  // namespace loopsmith::analysis
