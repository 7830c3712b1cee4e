// The gain-file reader, and the runtime configuration made from each of its joints.
#include "fuzz_target.hpp"
#include "loopsmith/error.hpp"
#include "loopsmith/io/gain_file.hpp"
#include "loopsmith/model/gains.hpp"

LOOPSMITH_FUZZ_TARGET({
  const auto g = loopsmith::io::parse_gain_file(text, "fuzz.toml");
  for (const auto& j : g.joints) loopsmith::model::servo_config(j);
})
