// Shares independent work among the cores: per-plant loops in analysis, simulations in design's
// tuning (private to lib/src).
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <thread>
#include <vector>

namespace loopsmith::analysis::detail {

/// Calls work(begin, end) over [0, n), split among the cores when n >= min_parallel.
template <typename Work>
void parallel_for(std::size_t n, Work&& work, std::size_t min_parallel = 4096) {
  const unsigned threads = n >= min_parallel ? std::max(1u, std::min(8u, std::thread::hardware_concurrency())) : 1u;
  if (threads <= 1) {
    work(std::size_t{0}, n);
    return;
  }
  std::vector<std::thread> pool;
  for (unsigned k = 0; k < threads; ++k) pool.emplace_back(work, n * k / threads, n * (k + 1) / threads);
  for (auto& t : pool) t.join();
}

/// Calls work(i) for every i in [0, n), each core taking the next index when it is free (for
/// items of unequal cost: a static split would leave one core with the long ones).
template <typename Work>
void parallel_each(std::size_t n, Work&& work) {
  const unsigned threads =
      static_cast<unsigned>(std::min<std::size_t>(std::max(1u, std::thread::hardware_concurrency()), n));
  std::atomic<std::size_t> next{0};
  const auto loop = [&] {
    for (std::size_t i; (i = next.fetch_add(1)) < n;) work(i);
  };
  std::vector<std::thread> pool;
  for (unsigned k = 1; k < threads; ++k) pool.emplace_back(loop);
  loop();
  for (auto& t : pool) t.join();
}

}  // namespace loopsmith::analysis::detail
