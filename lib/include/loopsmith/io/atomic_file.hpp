// Output files appear whole or not at all (DESIGN.md): the content goes to a temporary file
// beside the target, which is renamed over the target only once it is complete and flushed.
#pragma once

#include <string>
#include <string_view>

namespace loopsmith::io {

/// Writes content to path atomically; throws loopsmith::Error (naming the path and the
/// system's reason) when the file cannot be written. The temporary file never survives.
void write_file_atomically(const std::string& path, std::string_view content);

/// The whole content of a file; throws loopsmith::InputError (file: reason) when unreadable.
std::string read_file(const std::string& path);

}  // namespace loopsmith::io
