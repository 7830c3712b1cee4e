// The log CSV reader and what reads a log after it: column picking and checks, the stepped-sine
// and Welch analyses, and the frequency-response reader.
#include "fuzz_target.hpp"
#include "loopsmith/error.hpp"
#include "loopsmith/ident/frf.hpp"
#include "loopsmith/io/log_csv.hpp"
#include "loopsmith/io/frf_csv.hpp"

using namespace loopsmith;

LOOPSMITH_FUZZ_TARGET({
  const auto table = io::parse_log_csv(text, "fuzz.csv");
  if (io::is_frf_table(table)) {
    io::parse_frf_csv(table, std::string(text));
  } else {
    const auto s = io::load_signals(table, {});
    if (ident::looks_stepped(s))
      ident::analyze_stepped_sine(s);
    else if (s.t.size() >= 160)
      ident::analyze_welch(s);
  }
})
