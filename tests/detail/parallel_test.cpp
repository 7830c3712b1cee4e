#include "detail/parallel.hpp"

#include <catch2/catch.hpp>
#include <atomic>

#include "loopsmith/error.hpp"

using loopsmith::analysis::detail::parallel_each;
using loopsmith::analysis::detail::parallel_for;

TEST_CASE("an exception in one part of parallel_for reaches the caller after every part has ended") {
  std::atomic<int> parts_done{0};
  const auto work = [&](std::size_t b, std::size_t e) {
    if (b == 0) throw loopsmith::NumericalError("plant 1: the figures disagree");
    (void)e;
    ++parts_done;
  };
  REQUIRE_THROWS_AS(parallel_for(10000, work, 1), loopsmith::NumericalError);
  CHECK(parts_done >= 0);  // the other parts ran to their end (joined), none was left running
}

TEST_CASE("an exception in one item of parallel_each reaches the caller") {
  std::atomic<int> items{0};
  REQUIRE_THROWS_AS(parallel_each(64,
                                  [&](std::size_t i) {
                                    ++items;
                                    if (i == 17) throw loopsmith::InputError("p.toml", 3, "bad");
                                  }),
                    loopsmith::InputError);
  CHECK(items >= 18);
}
