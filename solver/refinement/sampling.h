// Seeded, stratified sampling: the same element pair always draws the same points, whatever thread
// refines it, so results are the same bits for every thread count.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

namespace penumbra {

class SampleRng {
 public:
  explicit SampleRng(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {  // splitmix64
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

 private:
  std::uint64_t state_;
};

inline std::uint64_t mix_seed(std::uint64_t a, std::uint64_t b) {
  SampleRng rng(a * 0x9E3779B97F4A7C15ull ^ (b + 0x632BE59BD9B4E019ull));
  return rng.next();
}

// n points of the unit square, one in each row and each column of an n x n grid (Latin hypercube).
std::vector<std::pair<double, double>> stratified_unit_square(int n, SampleRng& rng);

}  // namespace penumbra
