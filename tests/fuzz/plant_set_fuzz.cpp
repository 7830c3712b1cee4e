// The plant-set TOML reader.
#include "fuzz_target.hpp"
#include "loopsmith/error.hpp"
#include "loopsmith/io/plant_set.hpp"

LOOPSMITH_FUZZ_TARGET({ loopsmith::io::parse_plant_set(text, "fuzz.toml"); })
