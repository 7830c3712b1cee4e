// The log reader: a byte-order mark, a repeated column name, and the header's real line.
#include "loopsmith/io/log_csv.hpp"

#include <catch2/catch.hpp>
#include <string>

#include "loopsmith/error.hpp"

using namespace loopsmith;

TEST_CASE("log csv: a UTF-8 byte-order mark is skipped") {
  const std::string plain = "t,u,y\n0,1,2\n0.01,3,4\n";
  const auto a = io::parse_log_csv(plain, "a.csv");
  const auto b = io::parse_log_csv("\xEF\xBB\xBF" + plain, "b.csv");
  CHECK(b.names == a.names);
  CHECK(b.columns == a.columns);
  CHECK(b.header_line == 1);
}

TEST_CASE("log csv: a repeated column name is refused on the header's line") {
  try {
    io::parse_log_csv("# rig log\n# 2 rows\nt,u,y,y\n0,1,2,3\n", "r.csv");
    FAIL("a repeated column was read");
  } catch (const InputError& e) {
    CHECK(e.line() == 3);
    CHECK(e.message() == "column 4 of the header, `y`, repeats column 3");
  }
}

TEST_CASE("log csv: a missing column names the header's line, not line 1") {
  const auto t = io::parse_log_csv("# comment\n\nt,u,pos\n0,1,2\n", "renamed.csv");
  try {
    static_cast<void>(t.get("y", ""));
    FAIL("no error");
  } catch (const InputError& e) {
    CHECK(e.line() == 3);
  }
}
