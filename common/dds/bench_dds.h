#pragma once
// `navrl bench dds`: transport throughput and latency between two real processes on this
// host, for the local profile and Fast DDS' built-in transports (DESIGN.md §8):
//   (a) 6 MB weight blobs (weights QoS: each write is followed by waiting for the ack, as
//       the learner broadcasts), (b) experience chunks of 8x64 transitions (a burst for
//       throughput, then one-at-a-time writes for latency), (c) 480x270 uint16 depth frames.
// The parent process writes; it starts `navrl bench dds-peer` as the reader, which checks
// every sample (SHA-256 / CRC-32) and reports receive times on its stdout.

#include <string>
#include <vector>

namespace navrl::cli {
class CommandRegistry;
}

namespace navrl::dds {

void register_bench_dds(cli::CommandRegistry& registry);

}  // namespace navrl::dds
