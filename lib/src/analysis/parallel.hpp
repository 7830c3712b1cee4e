// Shares independent per-plant work among the cores when a set is large enough to pay for the
// threads (private to lib/src/analysis).
#pragma once

#include <algorithm>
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

}  // namespace loopsmith::analysis::detail
