// One libFuzzer entry point a reader (tests/fuzz/<reader>_fuzz.cpp). Bad input must end in a
// loopsmith::Error (what the tools turn into exit 2); anything else, a crash, a hang, a
// sanitizer report or another exception, is a finding.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

#define LOOPSMITH_FUZZ_TARGET(body)                                                  \
  extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) { \
    const std::string_view text(reinterpret_cast<const char*>(data), size);        \
    (void)text;                                                                      \
    try {                                                                            \
      body;                                                                          \
    } catch (const loopsmith::Error&) {                                              \
    }                                                                                \
    return 0;                                                                        \
  }
