// Seeded random streams. Every random number in BRIDS comes from a stream derived from
// (run seed, stream name, agent id), so a run is reproducible bit for bit, in one process
// or across many: the distributed simulator and each agent process derive the same
// streams as the in-process runner. No library uses a global RNG.
//
// The generator is xoshiro256** seeded through splitmix64; the normal variate is our own
// (Marsaglia polar), not std::normal_distribution, so results do not depend on the
// standard library's implementation.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

namespace brids {

class RandomStream {
 public:
  // The stream for (run_seed, name, id). Streams with any differing part are independent.
  RandomStream(std::uint64_t run_seed, std::string_view name, std::uint32_t id = 0);

  std::uint64_t NextU64();
  // Uniform in [0, 1).
  double Uniform();
  // Uniform in [lo, hi).
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Uniform integer in [0, n); n > 0.
  std::uint32_t Index(std::uint32_t n);
  // Standard normal, then scaled.
  double Normal(double mean = 0.0, double stddev = 1.0);

  // Full generator state, for checkpoints: restoring it continues the same sequence.
  struct State {
    std::array<std::uint64_t, 4> s;
    bool has_spare;
    double spare;
  };
  [[nodiscard]] State Save() const { return {s_, has_spare_, spare_}; }
  void Restore(const State& state);

 private:
  std::array<std::uint64_t, 4> s_{};
  bool has_spare_ = false;
  double spare_ = 0.0;
};

// The seed of episode 'episode' (1-based) of a run. The coordinator sends it in
// EpisodeControl; the simulator and every agent derive their streams for that episode from it.
std::uint64_t EpisodeSeed(std::uint64_t run_seed, std::uint32_t episode);

}  // namespace brids
