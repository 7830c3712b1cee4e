#include "loopsmith/io/atomic_file.hpp"

#include <catch2/catch.hpp>
#include <filesystem>

#include "loopsmith/error.hpp"

using namespace loopsmith;
namespace fs = std::filesystem;

TEST_CASE("atomic file: writes whole, replaces, leaves no temporary") {
  const fs::path dir = fs::temp_directory_path() / "loopsmith_atomic_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string path = (dir / "out.txt").string();
  io::write_file_atomically(path, "first\n");
  CHECK(io::read_file(path) == "first\n");
  io::write_file_atomically(path, "second\n");
  CHECK(io::read_file(path) == "second\n");
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir)) entries += e.is_regular_file();
  CHECK(entries == 1);
  fs::remove_all(dir);
}

TEST_CASE("atomic file: an unwritable place throws and leaves nothing") {
  CHECK_THROWS_AS(io::write_file_atomically("/nonexistent-dir/x.txt", "x"), Error);
  CHECK_THROWS_AS(io::read_file("/nonexistent-dir/x.txt"), InputError);
}
