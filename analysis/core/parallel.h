// parallel_for over [0, n) with a fixed number of threads and a static interleaved schedule, so the
// work each index does (and so the result) never depends on timing. The exception of the lowest
// failing index is rethrown.
#pragma once
#include <exception>
#include <functional>
#include <thread>
#include <vector>

#include "analysis/core/errors.h"

namespace ledvae {

inline int hardware_threads() {
  const unsigned n = std::thread::hardware_concurrency();
  return n == 0 ? 1 : static_cast<int>(n);
}

// A --threads value: 0 means every core; negative is a UsageError.
inline int resolve_threads(int requested) {
  if (requested < 0) throw UsageError("--threads must be 0 (all cores) or positive");
  return requested > 0 ? requested : hardware_threads();
}

inline void parallel_for(long long n, int threads, const std::function<void(long long)>& body) {
  threads = std::max(1, std::min<int>(threads, static_cast<int>(std::min<long long>(n, 1 << 20))));
  if (threads <= 1) {
    for (long long i = 0; i < n; ++i) body(i);
    return;
  }
  std::vector<std::exception_ptr> errors(static_cast<size_t>(threads));
  std::vector<long long> failed_at(static_cast<size_t>(threads), -1);
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t)
    pool.emplace_back([&, t] {
      for (long long i = t; i < n; i += threads) {
        try {
          body(i);
        } catch (...) {
          errors[t] = std::current_exception();
          failed_at[t] = i;
          return;
        }
      }
    });
  for (auto& th : pool) th.join();
  int first = -1;
  for (int t = 0; t < threads; ++t)
    if (errors[t] && (first < 0 || failed_at[t] < failed_at[first])) first = t;
  if (first >= 0) std::rethrow_exception(errors[first]);
}

}  // namespace ledvae
