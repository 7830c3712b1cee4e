#include "loopsmith/model/plant.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>

#include "loopsmith/error.hpp"
#include "loopsmith/lti/state_space.hpp"

namespace loopsmith::model {

std::complex<double> Plant::at(double w) const noexcept {
  return tf.at(w) * std::polar(1.0, -w * delay_s);
}

void require_delay(double delay_s, const char* field) {
  if (!(delay_s >= 0.0 && std::isfinite(delay_s)))
    throw UsageError(fmt::format("`{}` {} must be a time >= 0 s", field, delay_s));
}

int delay_samples(double delay_s, double T, const std::string& what) {
  // As lti::zoh splits it: a fraction below 1e-12 of a sample is none.
  const double q = std::floor(delay_s / T + 1e-12);
  const double n = q + (delay_s - q * T > 1e-12 * T ? 1.0 : 0.0);
  if (!(n <= kMaxDelaySamples))
    throw UsageError(fmt::format("{}: a delay of {:g} s is {:.4g} samples at {:g} Hz: a sampled loop holds at most {} "
                                 "samples of delay (each is a state of the loop)",
                                 what, delay_s, delay_s / T, 1.0 / T, kMaxDelaySamples));
  return static_cast<int>(n);
}

lti::Zpk loop_plant(const Plant& p, double T, double extra) {
  lti::Zpk z = lti::zpk(p.tf);
  const double delay = p.delay_s + extra;
  if (T <= 0.0) {
    z.delay_s = delay;
    return z;
  }
  delay_samples(delay, T, p.name);
  return lti::sampled_plant(z, T, delay);
}

std::string PlantUncertainty::name(std::size_t i) const {
  return fmt::format("{}[{}]", parameters[i].numerator ? "num" : "den", parameters[i].index);
}

std::vector<ConditionGroup> condition_groups(const std::vector<Plant>& plants) {
  std::vector<ConditionGroup> groups;
  std::vector<std::string> order;  // the conditions, as they first appear
  for (const Plant& p : plants)
    for (const auto& [c, v] : p.conditions)
      if (std::find(order.begin(), order.end(), c) == order.end()) order.push_back(c);
  for (const std::string& c : order)
    for (std::size_t i = 0; i < plants.size(); ++i)
      for (const auto& cv : plants[i].conditions) {
        if (cv.first != c) continue;
        const std::string& v = cv.second;
        auto g = std::find_if(groups.begin(), groups.end(), [&](const ConditionGroup& x) { return x.condition == c && x.value == v; });
        if (g == groups.end()) groups.push_back({c, v, {}}), g = groups.end() - 1;
        g->plants.push_back(i);
      }
  return groups;
}

void perturbed_coefficients(const Plant& p, const double* delta, std::vector<double>& num, std::vector<double>& den) {
  const auto& n0 = p.tf.num().ascending();
  const auto& d0 = p.tf.den().ascending();
  num.assign(n0.begin(), n0.end());
  den.assign(d0.begin(), d0.end());
  if (p.uncertainty)
    for (std::size_t i = 0; i < p.uncertainty->parameters.size(); ++i) {
      const auto& c = p.uncertainty->parameters[i];
      std::vector<double>& v = c.numerator ? num : den;
      v[v.size() - 1 - c.index] += delta[i];  // (the index counts from the leading coefficient)
    }
}

lti::TransferFunction perturbed(const Plant& p, const double* delta) {
  std::vector<double> num, den;
  perturbed_coefficients(p, delta, num, den);
  return {lti::Polynomial::from_ascending(std::move(num)), lti::Polynomial::from_ascending(std::move(den))};
}

const Plant* find_plant(const std::vector<Plant>& plants, const std::string& name) {
  for (const Plant& p : plants)
    if (p.name == name) return &p;
  return nullptr;
}

const Plant& pick_plant(const PlantSet& set, const std::string& name) {
  if (set.plants.empty()) throw InputError(set.source, 0, "no [[plant]] in the plant set");
  if (name.empty()) return set.plants.front();
  if (const Plant* p = find_plant(set.plants, name)) return *p;
  std::string names;
  for (const auto& p : set.plants) names += (names.empty() ? "" : ", ") + p.name;
  throw InputError(set.source, 0, "no plant named `" + name + "`; the plants are: " + names);
}

void require_strictly_proper(const Plant& plant, const std::string& source) {
  if (!plant.tf.is_strictly_proper())
    throw InputError(source, plant.line, "plant `" + plant.name + "` is not strictly proper");
}

}  // namespace loopsmith::model
