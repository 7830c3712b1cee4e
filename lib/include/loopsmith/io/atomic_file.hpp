// Output files appear whole or not at all, and nothing that is not a file is ever replaced
// (loopsmith-files(5), "Output files"):
//   - a regular file (or a name not yet taken): the content goes to a uniquely named temporary
//     file beside it, is fsync'ed, renamed over the target, and the directory fsync'ed; the
//     temporary never survives (removed on an error, on destruction, and by remove_temp_files()
//     from a signal handler);
//   - a symbolic link: the same, beside the link's final target, which is what gets written;
//   - a device, FIFO or socket (/dev/null, /dev/stdout, a pipe): written through, never replaced;
//   - a directory, or a file the user may not write (mode 0444, not root): refused.
// Every failure to write (a full disk, a closed pipe) throws loopsmith::Error naming the path and
// the system's reason: a truncated output never passes for a written one.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace loopsmith::io {

/// An output being written; commit() makes it appear.
class OutputFile {
 public:
  /// Opens the output; throws Error when the target is a directory, read-only, or cannot be
  /// created (naming the path and the reason).
  explicit OutputFile(const std::string& path);
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;
  /// Not committed: the temporary file is removed, the target untouched.
  ~OutputFile();

  /// Appends; throws Error on a failed write.
  void write(std::string_view data);
  /// Flushes and publishes: fsync, rename over the target, fsync of its directory (a device or
  /// FIFO: just the close). Throws Error when any step fails; nothing is published then.
  void commit();

  /// The file really written (a symlink's final target). Unit: a path
  const std::string& target() const noexcept { return target_; }

 private:
  void fail(const char* what, int error);
  std::string path_;    // as given
  std::string target_;  // what is written
  std::string temp_;    // the temporary file; empty when written through
  int fd_ = -1;
  int slot_ = -1;       // in the temporary-file registry
  int mode_ = 0;        // the permission bits the published file gets
  bool through_ = false;
  bool committed_ = false;
};

/// Writes content to path as OutputFile does.
void write_file_atomically(const std::string& path, std::string_view content);

/// Removes every temporary output file still open in this process. Async-signal-safe: a signal
/// handler calls it before the process dies.
void remove_temp_files() noexcept;

/// Whether path names an existing device, FIFO or socket (written through, never replaced).
bool is_special_file(const std::string& path);

/// The largest file a reader takes (loopsmith-files(5), "Limits"): a TOML file (plant set,
/// compensator, gain file) of 256 MiB, a CSV (log, frequency response, trajectory) of 1 GiB. A
/// larger one, or a device that never ends (/dev/zero), is refused when the limit is reached,
/// not read until memory runs out.
inline constexpr std::size_t kMaxTomlBytes = std::size_t{256} << 20;
inline constexpr std::size_t kMaxCsvBytes = std::size_t{1} << 30;

/// The whole content of a file, at most max_bytes; throws loopsmith::InputError (file: reason)
/// when unreadable or larger.
std::string read_file(const std::string& path, std::size_t max_bytes);

}  // namespace loopsmith::io
