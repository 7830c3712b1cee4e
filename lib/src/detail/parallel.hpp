// Shares independent work among the cores: per-plant loops in analysis, simulations in design's
// tuning (private to lib/src).
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace loopsmith::analysis::detail {

// The first exception a worker threw, rethrown on the calling thread once all have joined (an
// exception escaping a std::thread would terminate the process).
class FirstError {
 public:
  template <typename F>
  void run(F&& f) noexcept {
    try {
      f();
    } catch (...) {
      const std::lock_guard<std::mutex> lock(m_);
      if (!e_) e_ = std::current_exception();
    }
  }
  void rethrow() const {
    if (e_) std::rethrow_exception(e_);
  }

 private:
  std::mutex m_;
  std::exception_ptr e_;
};

/// Calls work(begin, end) over [0, n), split among the cores when n >= min_parallel. An
/// exception from any part is rethrown here after every part has ended.
template <typename Work>
void parallel_for(std::size_t n, Work&& work, std::size_t min_parallel = 4096) {
  const unsigned threads = n >= min_parallel ? std::max(1u, std::min(8u, std::thread::hardware_concurrency())) : 1u;
  if (threads <= 1) {
    work(std::size_t{0}, n);
    return;
  }
  FirstError error;
  std::vector<std::thread> pool;
  for (unsigned k = 0; k < threads; ++k)
    pool.emplace_back([&, k] { error.run([&] { work(n * k / threads, n * (k + 1) / threads); }); });
  for (auto& t : pool) t.join();
  error.rethrow();
}

/// Calls work(i) for every i in [0, n), each core taking the next index when it is free (for
/// items of unequal cost: a static split would leave one core with the long ones).
template <typename Work>
void parallel_each(std::size_t n, Work&& work) {
  const unsigned threads =
      static_cast<unsigned>(std::min<std::size_t>(std::max(1u, std::thread::hardware_concurrency()), n));
  std::atomic<std::size_t> next{0};
  FirstError error;
  const auto loop = [&] {
    error.run([&] {
      for (std::size_t i; (i = next.fetch_add(1)) < n;) work(i);
    });
  };
  std::vector<std::thread> pool;
  for (unsigned k = 1; k < threads; ++k) pool.emplace_back(loop);
  loop();
  for (auto& t : pool) t.join();
  error.rethrow();
}

}  // namespace loopsmith::analysis::detail
