// Seeded random numbers that are bit-identical on every platform: std::mt19937_64 (its output is
// fixed by the standard) with our own uniform and normal transforms (std's distributions are not).
#pragma once
#include <cstdint>
#include <random>

namespace ledvae {

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}
  // A generator for stream `stream` of `seed` (e.g. one per subject), independent of call order.
  static Rng stream(std::uint64_t seed, std::uint64_t stream);
  double uniform();   // in (0, 1), 53 random bits
  double normal();    // standard normal (Marsaglia polar method)
  std::uint64_t next() { return engine_(); }
  std::uint64_t below(std::uint64_t n);  // uniform integer in [0, n)

 private:
  std::mt19937_64 engine_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

std::uint64_t splitmix64(std::uint64_t x);

}  // namespace ledvae
