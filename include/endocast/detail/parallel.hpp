#pragma once
// A minimal parallel loop over [0, n) with static chunks: results never depend on the number
// of threads, since every index is computed by the same code whichever thread runs it.

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace endocast::detail {

inline unsigned resolve_threads(unsigned requested) noexcept {
  if (requested != 0) return requested;
  const unsigned hw = std::thread::hardware_concurrency();
  return hw == 0 ? 1 : hw;
}

/// Calls body(i) for i in [0, n) on `threads` threads (0: all cores); rethrows the first
/// exception a body throws. Threads take contiguous chunks of indices (about 16 per thread, so
/// uneven work still evens out): neighbouring items, such as lines of voxels next to each other
/// in memory, stay on one thread instead of sharing cache lines between two.
template <class Body>
void parallel_for(std::uint64_t n, unsigned threads, Body&& body) {
  threads = static_cast<unsigned>(std::min<std::uint64_t>(resolve_threads(threads), std::max<std::uint64_t>(n, 1)));
  if (threads <= 1) {
    for (std::uint64_t i = 0; i < n; ++i) body(i);
    return;
  }
  constexpr std::uint64_t chunks_per_thread = 16;
  const std::uint64_t chunk = std::max<std::uint64_t>(1, n / (std::uint64_t(threads) * chunks_per_thread));
  std::atomic<std::uint64_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&] {
    try {
      for (std::uint64_t first; (first = next.fetch_add(chunk)) < n;) {
        const std::uint64_t last = std::min(n, first + chunk);
        for (std::uint64_t i = first; i < last; ++i) body(i);
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
      next.store(n);
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(threads - 1);
  for (unsigned t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace endocast::detail
