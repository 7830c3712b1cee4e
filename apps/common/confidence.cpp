#include "common/confidence.hpp"

#include <fmt/format.h>
#include <string>

#include "loopsmith/error.hpp"

namespace loopsmith::app {

void add_confidence_flags(CLI::App& a, ConfidenceFlags& f, const char* what) {
  a.add_option("--confidence", f.confidence,
               std::string(what) + " with its interval of this probability (e.g. 0.95), from the plants' covariance; "
                                   "the checks then hold for the interval's bound");
  a.add_option("--samples", f.samples, "with --confidence: Monte Carlo samples a plant")->capture_default_str();
  a.add_option(f.seed_flag, f.seed, "with --confidence: the Monte Carlo's seed")->capture_default_str();
}

std::optional<analysis::UncertaintyOptions> uncertainty_options(const CLI::App& a, const ConfidenceFlags& f) {
  if (!f.confidence) {
    if (a.count("--samples") || a.count(f.seed_flag))
      throw UsageError(fmt::format("--samples and {} are for --confidence", f.seed_flag));
    return std::nullopt;
  }
  analysis::UncertaintyOptions uo;
  uo.confidence = *f.confidence;
  uo.samples = f.samples;
  uo.seed = f.seed;
  return uo;
}

}  // namespace loopsmith::app
