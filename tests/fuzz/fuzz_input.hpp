// Helpers shared by the fuzz targets: a cursor over the fuzzer's bytes, and the check that
// turns a broken invariant into a crash libFuzzer (or the corpus replay driver) reports.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <span>
#include <string_view>

namespace brids::fuzz {

// Aborts with 'what' when 'ok' is false: libFuzzer saves the input as a crash, the replay
// driver (replay_main.cpp) fails its CTest case.
inline void Require(bool ok, std::string_view what) {
  if (!ok) {
    std::fprintf(stderr, "fuzz invariant broken: %.*s\n", static_cast<int>(what.size()),
                 what.data());
    std::abort();
  }
}

// Takes control bytes off the front of the input; the rest is the payload.
class Input {
 public:
  Input(const std::uint8_t* data, std::size_t size) : bytes_(data, size) {}
  std::uint8_t Byte() {
    if (bytes_.empty()) return 0;
    const std::uint8_t b = bytes_.front();
    bytes_ = bytes_.subspan(1);
    return b;
  }
  std::int16_t Int16() {
    const auto lo = Byte();
    const auto hi = Byte();
    return static_cast<std::int16_t>(lo | (hi << 8));
  }
  // The next 'n' bytes (fewer at the end).
  std::span<const std::uint8_t> Take(std::size_t n) {
    n = n < bytes_.size() ? n : bytes_.size();
    auto head = bytes_.first(n);
    bytes_ = bytes_.subspan(n);
    return head;
  }
  [[nodiscard]] std::span<const std::uint8_t> rest() const { return bytes_; }
  [[nodiscard]] bool empty() const { return bytes_.empty(); }

 private:
  std::span<const std::uint8_t> bytes_;
};

}  // namespace brids::fuzz
