// The one wrapper every loopsmith tool runs in: CLI11 parse errors and bad input become exit
// 2 with `tool: message` on stderr; --help and --version print to stdout and exit 0; stdout is
// checked before exiting 0 (a full disk must not pass for success). Exit codes are the
// project's (loopsmith(7)), not CLI11's.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "loopsmith/io/units.hpp"

namespace loopsmith::app {

/// 0 success, 1 a check asked for failed, 2 bad usage or input, 3 a numerical failure; 70 (the
/// sysexits EX_SOFTWARE) an internal error: a bug, never a verdict on the input.
enum ExitCode : int { kOk = 0, kCheckFailed = 1, kBadInput = 2, kNumerical = 3, kInternal = 70 };

/// The library names the fields of its options in messages (`DesignSpecs::gm_min_db`); a tool
/// names its flags. Pairs (field, flag): every backquoted field in a message becomes its flag.
using FieldFlags = std::vector<std::pair<std::string, std::string>>;

/// setup adds the flags; run does the work after parsing and returns the exit code. An error's
/// message has its fields translated to flags by `flags`.
int run_tool(const std::string& name, const std::string& description, int argc, char** argv,
             const std::function<void(CLI::App&)>& setup, const std::function<int()>& run,
             const FieldFlags& flags = {});

/// The message with every backquoted field of `flags` replaced by its flag.
std::string translate(std::string message, const FieldFlags& flags);

/// A plain number for a flag, all of the text; UsageError "FLAG TEXT: WHAT" otherwise.
double parse_number(const std::string& text, const std::string& flag, const std::string& what);

/// The validator of every --sample-rate: a positive, finite number of Hz. It runs only when the
/// flag is given; leaving the flag out is how a loop is analysed continuous, and 0 is refused (a
/// script's empty or zero variable must not turn a sampled check into a continuous one).
CLI::Validator positive_rate();

/// A flag that carries a physical quantity (loopsmith(7), "Units"): its text is read by
/// io::parse_quantity into `target` (in the quantity's base unit) when the flag is given, so a
/// bare number or a wrong unit is exit 2 at parse time. The help shows the default with its unit.
CLI::Option* add_quantity(CLI::App& app, const std::string& names, double& target, io::Quantity q,
                          const std::string& help);

/// Diagnostics on stderr, prefixed "tool: ".
void warn(const std::string& tool, const std::string& message);

/// Writes text to stdout, or to the file atomically when path is not empty.
void emit(const std::string& path, const std::string& text);

}  // namespace loopsmith::app
