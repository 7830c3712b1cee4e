// `--confidence P [--samples N] [--seed S]` of the checking tools (nichols, qft-drive,
// df-limitcycle; design-comp's seed flag is --confidence-seed): each figure with its interval from the plant set's covariance
// (analysis/uncertainty.hpp). --samples and --seed without --confidence are refused.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "loopsmith/analysis/uncertainty.hpp"

namespace loopsmith::app {

struct ConfidenceFlags {
  std::optional<double> confidence;
  long samples = 10000;
  std::uint64_t seed = 1;
  std::string seed_flag = "--seed";  ///< design-comp's --seed is its search's: there --confidence-seed
};

/// what: the figure the intervals are of, for the help ("each figure", "each drive peak").
void add_confidence_flags(CLI::App& app, ConfidenceFlags& flags, const char* what);
/// The options, or nothing without --confidence; UsageError for --samples or --seed alone.
std::optional<analysis::UncertaintyOptions> uncertainty_options(const CLI::App& app, const ConfidenceFlags& flags);

}  // namespace loopsmith::app
