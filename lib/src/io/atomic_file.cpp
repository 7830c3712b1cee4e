#include "loopsmith/io/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <sstream>
#include <utility>
#include <vector>

#include "loopsmith/error.hpp"

namespace loopsmith::io {
namespace {

// The temporary files open in this process, for remove_temp_files() in a signal handler: fixed
// storage, no allocation, atomics only.
struct TempSlot {
  std::atomic<bool> taken{false};
  std::atomic<bool> ready{false};
  char path[4096] = {};
};
std::array<TempSlot, 64> g_temps;

int register_temp(const std::string& path) {
  if (path.size() >= sizeof(TempSlot::path)) return -1;
  for (std::size_t i = 0; i < g_temps.size(); ++i) {
    bool expected = false;
    if (g_temps[i].taken.compare_exchange_strong(expected, true)) {
      std::memcpy(g_temps[i].path, path.c_str(), path.size() + 1);
      g_temps[i].ready.store(true);
      return static_cast<int>(i);
    }
  }
  return -1;  // full: the file is still removed on every path but a signal
}

void release_temp(int slot) {
  if (slot < 0) return;
  g_temps[static_cast<std::size_t>(slot)].ready.store(false);
  g_temps[static_cast<std::size_t>(slot)].taken.store(false);
}

std::string dir_of(const std::string& path) {
  const auto slash = path.rfind('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

std::string name_of(const std::string& path) {
  const auto slash = path.rfind('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

// Follows symbolic links to the file they finally name (which need not exist yet).
std::string final_target(const std::string& path) {
  std::string p = path;
  for (int hops = 0; hops < 40; ++hops) {
    struct stat st{};
    if (::lstat(p.c_str(), &st) != 0 || !S_ISLNK(st.st_mode)) return p;
    std::array<char, 4096> buf{};
    const ssize_t n = ::readlink(p.c_str(), buf.data(), buf.size() - 1);
    if (n < 0) throw Error(fmt::format("{}: cannot read the symbolic link: {}", path, std::strerror(errno)));
    std::string link(buf.data(), static_cast<std::size_t>(n));
    p = !link.empty() && link[0] == '/' ? link : dir_of(p) + "/" + link;
  }
  throw Error(fmt::format("{}: too many levels of symbolic links", path));
}

}  // namespace

bool is_special_file(const std::string& path) {
  struct stat st{};
  if (::stat(path.c_str(), &st) != 0) return false;
  return S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode) || S_ISFIFO(st.st_mode) || S_ISSOCK(st.st_mode);
}

OutputFile::OutputFile(const std::string& path) : path_(path), target_(final_target(path)) {
  struct stat st{};
  const bool exists = ::stat(target_.c_str(), &st) == 0;
  if (exists && S_ISDIR(st.st_mode)) throw Error(fmt::format("{}: is a directory, not a file to write", path_));
  if (exists && (S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode) || S_ISFIFO(st.st_mode) || S_ISSOCK(st.st_mode))) {
    through_ = true;
    fd_ = ::open(target_.c_str(), O_WRONLY | O_CLOEXEC);
    if (fd_ < 0) throw Error(fmt::format("{}: cannot write: {}", path_, std::strerror(errno)));
    return;
  }
  if (exists) {
    if (::access(target_.c_str(), W_OK) != 0)
      throw Error(fmt::format("{}: is read-only (mode {:04o}): not replaced", path_, st.st_mode & 07777));
    mode_ = static_cast<int>(st.st_mode & 07777);  // a replaced file keeps its permissions
  } else {
    const mode_t mask = ::umask(0);
    ::umask(mask);
    mode_ = static_cast<int>(0666 & ~mask);  // as any file the user creates
  }
  temp_ = dir_of(target_) + "/." + name_of(target_) + ".tmp.XXXXXX";
  fd_ = ::mkstemp(temp_.data());
  if (fd_ < 0) {
    const int e = errno;
    temp_.clear();
    throw Error(fmt::format("{}: cannot create a file there: {}", path_, std::strerror(e)));
  }
  slot_ = register_temp(temp_);
}

OutputFile::~OutputFile() {
  if (fd_ >= 0) ::close(fd_);
  if (!committed_ && !temp_.empty()) ::unlink(temp_.c_str());
  release_temp(slot_);
}

void OutputFile::fail(const char* what, int error) {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  if (!temp_.empty()) ::unlink(temp_.c_str());
  temp_.clear();
  release_temp(std::exchange(slot_, -1));
  throw Error(fmt::format("{}: {}: {}", path_, what, std::strerror(error)));
}

void OutputFile::write(std::string_view data) {
  if (fd_ < 0) throw Error(fmt::format("{}: the output is closed", path_));
  std::size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::write(fd_, data.data() + done, data.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail("cannot write", errno);
    }
    done += static_cast<std::size_t>(n);
  }
}

void OutputFile::commit() {
  if (fd_ < 0) throw Error(fmt::format("{}: the output is closed", path_));
  if (through_) {
    const int r = ::close(fd_);
    fd_ = -1;
    if (r != 0) fail("cannot write", errno);
    committed_ = true;
    return;
  }
  if (::fsync(fd_) != 0) fail("cannot write (fsync)", errno);
  if (::fchmod(fd_, static_cast<mode_t>(mode_)) != 0) fail("cannot set the permissions", errno);
  const int r = ::close(fd_);
  fd_ = -1;
  if (r != 0) fail("cannot write", errno);
  if (::rename(temp_.c_str(), target_.c_str()) != 0) fail("cannot write (rename)", errno);
  committed_ = true;
  release_temp(std::exchange(slot_, -1));
  const int dir = ::open(dir_of(target_).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir >= 0) {
    // A file system that cannot sync a directory (EINVAL) has nothing more to make durable.
    const int s = ::fsync(dir);
    const int e = errno;
    ::close(dir);
    if (s != 0 && e != EINVAL) throw Error(fmt::format("{}: cannot write (fsync of its directory): {}", path_, std::strerror(e)));
  }
}

void write_file_atomically(const std::string& path, std::string_view content) {
  OutputFile f(path);
  f.write(content);
  f.commit();
}

void remove_temp_files() noexcept {
  for (auto& s : g_temps)
    if (s.ready.load()) ::unlink(s.path);
}

std::string read_file(const std::string& path, std::size_t max_bytes) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError(path, 0, "is a directory, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, std::string("cannot open: ") + std::strerror(errno));
  const auto too_large = [&] {
    return InputError(path, 0, fmt::format("larger than the {} MiB a file of this kind may be (loopsmith-files(5), "
                                           "\"Limits\")",
                                           max_bytes >> 20));
  };
  if (std::filesystem::is_regular_file(path, ec)) {
    const auto size = std::filesystem::file_size(path, ec);
    if (!ec && size > max_bytes) throw too_large();
  }
  // Read in blocks up to the limit: a device or FIFO has no size to check first.
  std::string text;
  std::vector<char> block(std::size_t{1} << 20);
  while (in) {
    in.read(block.data(), static_cast<std::streamsize>(block.size()));
    const auto got = static_cast<std::size_t>(in.gcount());
    if (text.size() + got > max_bytes) throw too_large();
    text.append(block.data(), got);
  }
  if (in.bad()) throw InputError(path, 0, "cannot read");
  return text;
}

}  // namespace loopsmith::io
