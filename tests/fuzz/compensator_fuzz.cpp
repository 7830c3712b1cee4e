// The compensator TOML reader.
#include "fuzz_target.hpp"
#include "loopsmith/error.hpp"
#include "loopsmith/io/compensator_file.hpp"

LOOPSMITH_FUZZ_TARGET({ loopsmith::io::parse_compensator(text, "fuzz.toml"); })
