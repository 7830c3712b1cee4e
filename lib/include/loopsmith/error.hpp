// loopsmith's errors for bad input (STYLE.md, "Errors in three tiers", tier 2).
//
// A broken invariant is a bug and asserts; a numerical outcome (no crossover, did not converge)
// is a value in a result struct; only input that cannot be used throws, and the message says
// where it is (file, line) and which rule it broke, so that a tool can print
// `tool: file:line: what is wrong` and exit 2.
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

namespace loopsmith {

/// Text as a message may show it: control characters (but newline and tab) as \xNN, so that a
/// NUL from an input does not end the message there nor an escape sequence reach a terminal.
std::string printable(std::string_view text);

/// Base class of every exception loopsmith throws on purpose. Its message shows control
/// characters as \xNN: a message echoes input (a key, a name, a column), and a NUL in it would
/// end what() there, an escape sequence would reach the user's terminal.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message);
};

/// Bad input found while reading or validating a file. what() is "file:line: message"
/// (or "file: message" when no line applies).
class InputError : public Error {
 public:
  InputError(std::string file, int line, const std::string& message);
  /// File the error is in; empty when the input did not come from a file.
  const std::string& file() const noexcept { return file_; }
  /// 1-based line, or 0 when the error concerns the file as a whole.
  int line() const noexcept { return line_; }
  /// The message without the location prefix.
  const std::string& message() const noexcept { return message_; }

 private:
  std::string file_;
  int line_ = 0;
  std::string message_;
};

/// Bad usage: a flag value that breaks a rule (negative sample rate, unknown unit, ...).
class UsageError : public Error {
 public:
  using Error::Error;
};

/// A computation that cannot stand behind its answer: a figure that disagreed with its
/// independent check where the caller needed one (tools exit 3). Outcomes a caller can use (no
/// crossover, did not converge) stay values in the result structs.
class NumericalError : public Error {
 public:
  using Error::Error;
};

}  // namespace loopsmith
