#include "loopsmith/model/plant.hpp"

namespace loopsmith::model {

const Plant* find_plant(const std::vector<Plant>& plants, const std::string& name) {
  for (const Plant& p : plants)
    if (p.name == name) return &p;
  return nullptr;
}

}  // namespace loopsmith::model
