// The one wrapper every loopsmith tool runs in: CLI11 parse errors and bad input become exit
// 2 with `tool: message` on stderr; --help and --version print to stdout and exit 0; stdout is
// checked before exiting 0 (a full disk must not pass for success). Exit codes are the
// project's (DESIGN.md), not CLI11's.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>

namespace loopsmith::app {

enum ExitCode : int { kOk = 0, kCheckFailed = 1, kBadInput = 2, kNumerical = 3 };

/// setup adds the flags; run does the work after parsing and returns the exit code.
int run_tool(const std::string& name, const std::string& description, int argc, char** argv,
             const std::function<void(CLI::App&)>& setup, const std::function<int()>& run);

/// A --sample-rate value: 0 (not given) or a positive finite number of Hz; UsageError otherwise.
void check_sample_rate(double hz);

/// Diagnostics on stderr, prefixed "tool: ".
void warn(const std::string& tool, const std::string& message);

/// Writes text to stdout, or to the file atomically when path is not empty.
void emit(const std::string& path, const std::string& text);

}  // namespace loopsmith::app
