#pragma once
#include <chrono>
#include <cstdint>

namespace navrl {

// Steady (monotonic) clock in nanoseconds. On Linux it is CLOCK_MONOTONIC, shared by all
// processes of a host, so stamps written by one process can be compared by another.
inline std::uint64_t steady_ns() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::steady_clock::now().time_since_epoch())
                                        .count());
}

}  // namespace navrl
