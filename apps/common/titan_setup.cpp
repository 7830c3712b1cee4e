#include "common/titan_setup.hpp"

#include "loopsmith/error.hpp"
#include "loopsmith/io/plant_set.hpp"
#include "loopsmith/model/plant.hpp"
#include "loopsmith/sim/hydraulic_joint.hpp"

namespace loopsmith::app {

void set_titan_plant(sim::FineMotionSetup& setup, const std::string& plant_file, const std::string& plant_name) {
  const model::PlantSet set = io::read_plant_set(plant_file);
  const model::Plant* chosen = &model::pick_plant(set, plant_name);
  try {
    (void)sim::from_plant(chosen->tf);
  } catch (const UsageError& e) {
    throw InputError(plant_file, chosen->line, e.what());
  }
  setup.arm.plant = chosen->tf;
}

}  // namespace loopsmith::app
