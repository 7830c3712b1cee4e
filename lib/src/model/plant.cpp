#include "loopsmith/model/plant.hpp"

#include "loopsmith/error.hpp"

namespace loopsmith::model {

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
