#pragma once
// Shapes, checksums and validation of ExperienceChunk and DepthFrame. The tensor layout is
// documented once, in idl/experience_chunk.idl; this code follows it field by field.
// Validation returns a reason instead of throwing: a bad sample is counted and dropped by
// the receiver, never fatal (STYLE.md §4).

#include <cstdint>
#include <string>

#include "depth_frame.h"
#include "experience_chunk.h"
#include "sim/observation_layout.h"

namespace navrl::messages {

struct ChunkShape {
  std::uint32_t num_steps = 8;  // T
  std::uint32_t num_envs = 64;  // B
  std::uint32_t obs_dim = kObsDim;
  std::uint32_t act_dim = kActionDim;
  std::uint32_t rnn_units = 0;  // H of rnn_state [B][H] (0: not recurrent)

  // The values of rnn_state: [B][H], and in the mirror layout (obs_dim 141) another [B][H],
  // the state of the policy run on the mirror images (idl/experience_chunk.idl).
  std::size_t rnn_state_size() const {
    return std::size_t{num_envs} * rnn_units * (obs_dim == kMirrorChunkObsDim ? 2 : 1);
  }
};

// Sets the shape fields and sizes every tensor of the chunk (values zeroed).
void resize_chunk(msg::ExperienceChunkV2& chunk, const ChunkShape& shape);
ChunkShape shape_of(const msg::ExperienceChunkV2& chunk);
// CRC-32 over the tensors in IDL order.
std::uint32_t chunk_checksum(const msg::ExperienceChunkV2& chunk);
// Fills chunk.checksum(); call after the tensors are final.
void seal_chunk(msg::ExperienceChunkV2& chunk);
// "" when the chunk is well formed: tensor sizes agree with T, B, obs_dim, act_dim, rnn_units (and
// with `expected` if given), all floats finite, flags 0/1, checksum matches.
std::string check_chunk(const msg::ExperienceChunkV2& chunk, const ChunkShape* expected = nullptr);
std::size_t chunk_payload_bytes(const ChunkShape& shape);

void resize_depth_frame(msg::DepthFrame& frame, std::uint32_t width, std::uint32_t height);
std::uint32_t depth_checksum(const msg::DepthFrame& frame);
void seal_depth_frame(msg::DepthFrame& frame);
// "" when width*height matches the data, max_range_mm > 0 and the checksum matches.
std::string check_depth_frame(const msg::DepthFrame& frame);

}  // namespace navrl::messages
