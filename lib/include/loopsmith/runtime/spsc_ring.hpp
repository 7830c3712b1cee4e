// A lock-free single-producer single-consumer ring (STYLE.md: logging leaves the loop through
// it; another thread drains it). Capacity fixed at construction; push() and pop() never
// allocate, lock or block: a full ring drops the record and counts it.
#pragma once

#include <atomic>
#include <cstddef>
#include <memory>

namespace loopsmith::runtime {

template <typename T>
class SpscRing {
 public:
  explicit SpscRing(std::size_t capacity) : n_(capacity + 1), buf_(std::make_unique<T[]>(capacity + 1)) {}

  /// Producer side. False (and the record counted as dropped) when the ring is full.
  bool push(const T& v) noexcept {
    const std::size_t h = head_.load(std::memory_order_relaxed);
    const std::size_t next = h + 1 == n_ ? 0 : h + 1;
    if (next == tail_.load(std::memory_order_acquire)) {
      dropped_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    buf_[h] = v;
    head_.store(next, std::memory_order_release);
    return true;
  }

  /// Producer side, without counting a drop: for a producer that may wait (lockstep runs).
  bool try_push(const T& v) noexcept {
    const std::size_t h = head_.load(std::memory_order_relaxed);
    const std::size_t next = h + 1 == n_ ? 0 : h + 1;
    if (next == tail_.load(std::memory_order_acquire)) return false;
    buf_[h] = v;
    head_.store(next, std::memory_order_release);
    return true;
  }

  /// Producer side: all count records or none (and the count counted as dropped), so that a
  /// period's records leave the loop together.
  bool push_all(const T* v, std::size_t count) noexcept {
    const std::size_t h = head_.load(std::memory_order_relaxed);
    const std::size_t t = tail_.load(std::memory_order_acquire);
    const std::size_t free = (t + n_ - h - 1) % n_;
    if (free < count) {
      dropped_.fetch_add(count, std::memory_order_relaxed);
      return false;
    }
    std::size_t k = h;
    for (std::size_t i = 0; i < count; ++i) {
      buf_[k] = v[i];
      k = k + 1 == n_ ? 0 : k + 1;
    }
    head_.store(k, std::memory_order_release);
    return true;
  }

  /// Consumer side.
  bool pop(T& v) noexcept {
    const std::size_t t = tail_.load(std::memory_order_relaxed);
    if (t == head_.load(std::memory_order_acquire)) return false;
    v = buf_[t];
    tail_.store(t + 1 == n_ ? 0 : t + 1, std::memory_order_release);
    return true;
  }

  std::size_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }

 private:
  std::size_t n_;
  std::unique_ptr<T[]> buf_;
  alignas(64) std::atomic<std::size_t> head_{0};
  alignas(64) std::atomic<std::size_t> tail_{0};
  std::atomic<std::size_t> dropped_{0};
};

}  // namespace loopsmith::runtime
