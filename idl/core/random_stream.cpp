#include "idl/core/random_stream.hpp"

#include <cmath>

namespace brids {
namespace {

std::uint64_t SplitMix64(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// FNV-1a over the stream name: stable across platforms and compilers.
std::uint64_t HashName(std::string_view name) {
  std::uint64_t h = 0xCBF29CE484222325ULL;
  for (unsigned char c : name) {
    h ^= c;
    h *= 0x100000001B3ULL;
  }
  return h;
}

std::uint64_t Rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

}  // namespace

RandomStream::RandomStream(std::uint64_t run_seed, std::string_view name, std::uint32_t id) {
  std::uint64_t x = run_seed;
  std::uint64_t mix = SplitMix64(x) ^ HashName(name);
  mix = SplitMix64(mix) ^ (static_cast<std::uint64_t>(id) * 0xD1B54A32D192ED03ULL);
  for (auto& word : s_) word = SplitMix64(mix);
}

std::uint64_t RandomStream::NextU64() {
  const std::uint64_t result = Rotl(s_[1] * 5, 7) * 9;
  const std::uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = Rotl(s_[3], 45);
  return result;
}

double RandomStream::Uniform() {
  return static_cast<double>(NextU64() >> 11) * 0x1.0p-53;
}

std::uint32_t RandomStream::Index(std::uint32_t n) {
  // Lemire's multiply-shift with rejection: unbiased.
  std::uint64_t m = (NextU64() >> 32) * n;
  auto low = static_cast<std::uint32_t>(m);
  if (low < n) {
    const std::uint32_t threshold = static_cast<std::uint32_t>(-n) % n;
    while (low < threshold) {
      m = (NextU64() >> 32) * n;
      low = static_cast<std::uint32_t>(m);
    }
  }
  return static_cast<std::uint32_t>(m >> 32);
}

double RandomStream::Normal(double mean, double stddev) {
  if (has_spare_) {
    has_spare_ = false;
    return mean + stddev * spare_;
  }
  double u = 0.0;
  double v = 0.0;
  double s = 0.0;
  do {
    u = 2.0 * Uniform() - 1.0;
    v = 2.0 * Uniform() - 1.0;
    s = u * u + v * v;
  } while (s >= 1.0 || s == 0.0);
  const double f = std::sqrt(-2.0 * std::log(s) / s);
  spare_ = v * f;
  has_spare_ = true;
  return mean + stddev * u * f;
}

std::uint64_t EpisodeSeed(std::uint64_t run_seed, std::uint32_t episode) {
  std::uint64_t x = run_seed ^ (static_cast<std::uint64_t>(episode) << 32 | episode);
  SplitMix64(x);
  return SplitMix64(x);
}

void RandomStream::Restore(const State& state) {
  s_ = state.s;
  has_spare_ = state.has_spare;
  spare_ = state.spare;
}

}  // namespace brids
