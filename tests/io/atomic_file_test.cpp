#include "loopsmith/io/atomic_file.hpp"

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <string>

#include "loopsmith/error.hpp"

using namespace loopsmith;
namespace fs = std::filesystem;

TEST_CASE("atomic file: writes whole, replaces, leaves no temporary") {
  const fs::path dir = fs::temp_directory_path() / "loopsmith_atomic_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string path = (dir / "out.txt").string();
  io::write_file_atomically(path, "first\n");
  CHECK(io::read_file(path, io::kMaxTomlBytes) == "first\n");
  io::write_file_atomically(path, "second\n");
  CHECK(io::read_file(path, io::kMaxTomlBytes) == "second\n");
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir)) entries += e.is_regular_file();
  CHECK(entries == 1);
  fs::remove_all(dir);
}

TEST_CASE("atomic file: an unwritable place throws and leaves nothing") {
  CHECK_THROWS_AS(io::write_file_atomically("/nonexistent-dir/x.txt", "x"), Error);
  CHECK_THROWS_AS(io::read_file("/nonexistent-dir/x.txt", io::kMaxTomlBytes), InputError);
}

TEST_CASE("read_file: a file past the limit is refused when the limit is reached, a device too") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "loopsmith_read_limit";
  fs::create_directories(dir);
  const std::string path = (dir / "big.toml").string();
  std::ofstream(path) << std::string(3 << 20, 'x');
  CHECK(io::read_file(path, std::size_t{4} << 20).size() == std::size_t{3} << 20);
  CHECK_THROWS_WITH(io::read_file(path, std::size_t{2} << 20),
                    Catch::Contains("big.toml: larger than the 2 MiB a file of this kind may be"));
  // /dev/zero never ends: read up to the limit, then refused (it used to be read to 2 GB).
  CHECK_THROWS_WITH(io::read_file("/dev/zero", std::size_t{8} << 20), Catch::Contains("larger than the 8 MiB"));
  fs::remove_all(dir);
}
