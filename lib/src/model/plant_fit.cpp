#include "loopsmith/model/plant_fit.hpp"

#include <algorithm>
#include <cmath>

namespace loopsmith::model {

std::pair<std::vector<double>, std::vector<double>> coefficient_stddev(const PlantFit& f) {
  const auto m = std::min(static_cast<std::size_t>(f.tf.num().degree() + 1), f.theta_stddev.size());
  std::vector<double> num(f.theta_stddev.begin(), f.theta_stddev.begin() + static_cast<long>(m));
  std::vector<double> den(f.theta_stddev.begin() + static_cast<long>(m), f.theta_stddev.end());
  while (den.size() < static_cast<std::size_t>(f.tf.den().degree() + 1)) den.push_back(0.0);
  return {num, den};
}

std::vector<std::complex<double>> sorted_poles(const PlantFit& f) {
  auto poles = f.tf.poles();
  for (auto& p : poles) {
    if (std::abs(p.real()) < 1e-12 * (1.0 + std::abs(p))) p.real(0.0);
    if (std::abs(p.imag()) < 1e-12 * (1.0 + std::abs(p))) p.imag(0.0);
  }
  std::sort(poles.begin(), poles.end(), [](auto a, auto b) {
    return std::abs(a) != std::abs(b) ? std::abs(a) < std::abs(b) : a.imag() > b.imag();
  });
  return poles;
}

}  // namespace loopsmith::model
