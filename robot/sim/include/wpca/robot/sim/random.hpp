#pragma once
// Counter-based randomness shared by the simulated Kinect and the drive
// model: draw n of stream `key` is a pure function of (key, n), so a seed
// means the same run with any standard library or thread count
// (std::normal_distribution is implementation-defined and differs between
// libstdc++ and libc++).

#include <cmath>
#include <cstdint>

namespace wpca::robot::sim {

// The splitmix64 finaliser (Steele, Lea and Flood, OOPSLA 2014): mix(0) is
// 0xE220A8397B1DCDAF, the first output of the reference splitmix64 seeded with 0.
[[nodiscard]] constexpr std::uint64_t mix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// 53 random bits as a double in the open interval (0, 1).
// (bits >> 11 < 2^53 converts exactly through a signed integer, which is cheaper.)
[[nodiscard]] constexpr double unit(std::uint64_t bits) { return (static_cast<double>(static_cast<std::int64_t>(bits >> 11)) + 0.5) * 0x1.0p-53; }

// A stream of standard normal draws: draw n uses mix(key ^ 2n) and
// mix(key ^ (2n + 1)) through Box–Muller, as the Kinect's lateral jitter does.
class CounterNormal {
 public:
  explicit CounterNormal(std::uint64_t seed) : key_(mix(seed)) {}
  double operator()() {
    const double radius = std::sqrt(-2.0 * std::log(unit(mix(key_ ^ (2 * draws_)))));
    const double angle = 2.0 * M_PI * unit(mix(key_ ^ (2 * draws_ + 1)));
    ++draws_;
    return radius * std::cos(angle);
  }
  // mean + sqrt(variance) * N(0, 1)
  double operator()(double mean, double variance) { return mean + std::sqrt(variance) * (*this)(); }
  [[nodiscard]] std::uint64_t draws() const { return draws_; }
  // Resumes the stream at draw n (draws are a pure function of the counter).
  void set_draws(std::uint64_t n) { draws_ = n; }

 private:
  std::uint64_t key_;
  std::uint64_t draws_ = 0;
};

}  // namespace wpca::robot::sim
