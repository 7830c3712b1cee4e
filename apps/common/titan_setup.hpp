// `--plant FILE [--plant-name NAME]` of the tools that simulate the Titan II for base-sensor
// control (tune-basesensor, servo-run): the plant its actuators are built from (sim::from_plant),
// refused (exit 2, naming the file and the plant's line) when no actuator can be built from it.
#pragma once

#include <string>

#include "loopsmith/sim/fine_motion_setup.hpp"

namespace loopsmith::app {

void set_titan_plant(sim::FineMotionSetup& setup, const std::string& plant_file, const std::string& plant_name);

}  // namespace loopsmith::app
