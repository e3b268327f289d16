#include "messages/experience_layout.h"

#include <gtest/gtest.h>

#include <cmath>

namespace navrl::messages {
namespace {

msg::ExperienceChunkV2 good_chunk() {
  msg::ExperienceChunkV2 c;
  resize_chunk(c, ChunkShape{8, 64, 77, 3});
  for (std::size_t i = 0; i < c.obs().size(); ++i)
    c.obs()[i] = 0.001f * static_cast<float>(i % 997);
  seal_chunk(c);
  return c;
}

TEST(ExperienceLayout, TensorSizesFollowTheIdl) {
  const msg::ExperienceChunkV2 c = good_chunk();
  EXPECT_EQ(c.obs().size(), 8u * 64 * 77);
  EXPECT_EQ(c.action().size(), 8u * 64 * 3);
  EXPECT_EQ(c.action_log_std().size(), 3u);
  EXPECT_EQ(c.last_obs().size(), 64u * 77);
  EXPECT_EQ(c.last_value().size(), 64u);
  // 8*64*(77+3+3+3) + 3 + 64*78 floats, plus two 8*64 byte flag tensors.
  EXPECT_EQ(chunk_payload_bytes(shape_of(c)), (8u * 64 * 86 + 3 + 64 * 78) * 4 + 2 * 8 * 64);
}

TEST(ExperienceLayout, WellFormedChunkPasses) {
  const msg::ExperienceChunkV2 c = good_chunk();
  const ChunkShape expected{8, 64, 77, 3};
  EXPECT_EQ(check_chunk(c, &expected), "");
}

TEST(ExperienceLayout, CorruptedPayloadFailsChecksum) {
  msg::ExperienceChunkV2 c = good_chunk();
  c.obs()[1234] += 1.0f;
  EXPECT_NE(check_chunk(c).find("checksum"), std::string::npos);
}

TEST(ExperienceLayout, NonFiniteValueIsRejected) {
  msg::ExperienceChunkV2 c = good_chunk();
  c.reward()[7] = std::nanf("");
  seal_chunk(c);  // the sender computed the checksum over the NaN
  EXPECT_NE(check_chunk(c).find("'reward' has a non-finite"), std::string::npos);
}

TEST(ExperienceLayout, WrongShapeIsRejected) {
  msg::ExperienceChunkV2 c = good_chunk();
  c.value().pop_back();
  seal_chunk(c);
  EXPECT_NE(check_chunk(c).find("'value' has 511 elements, expected 512"), std::string::npos);
  const msg::ExperienceChunkV2 d = good_chunk();
  const ChunkShape other{8, 32, 77, 3};
  EXPECT_NE(check_chunk(d, &other).find("expected T=8 B=32"), std::string::npos);
  msg::ExperienceChunkV2 e = good_chunk();
  e.num_envs(0);
  EXPECT_NE(check_chunk(e).find("zero dimension"), std::string::npos);
}

TEST(ExperienceLayout, RecurrentStateIsSizedCheckedAndCovered) {
  msg::ExperienceChunkV2 c;
  resize_chunk(c, ChunkShape{8, 4, 77, 3, 16});
  EXPECT_EQ(c.rnn_units(), 16u);
  EXPECT_EQ(c.rnn_state().size(), 4u * 16);
  for (std::size_t i = 0; i < c.rnn_state().size(); ++i) c.rnn_state()[i] = 0.01f * i;
  seal_chunk(c);
  const ChunkShape expected{8, 4, 77, 3, 16};
  EXPECT_EQ(check_chunk(c, &expected), "");
  const ChunkShape mlp{8, 4, 77, 3, 0};
  EXPECT_NE(check_chunk(c, &mlp).find("rnn_units=16, expected"), std::string::npos);
  // The checksum covers the state: a flipped value is caught.
  msg::ExperienceChunkV2 flipped = c;
  flipped.rnn_state()[5] += 1.f;
  EXPECT_NE(check_chunk(flipped).find("checksum"), std::string::npos);
  msg::ExperienceChunkV2 short_state = c;
  short_state.rnn_state().pop_back();
  seal_chunk(short_state);
  EXPECT_NE(check_chunk(short_state).find("'rnn_state' has 63 elements, expected 64"),
            std::string::npos);
  msg::ExperienceChunkV2 nan = c;
  nan.rnn_state()[0] = std::nanf("");
  seal_chunk(nan);
  EXPECT_NE(check_chunk(nan).find("'rnn_state' has a non-finite"), std::string::npos);
  // Without a state the checksum is the MLP chunk's of before V2 (no bytes added).
  msg::ExperienceChunkV2 m = good_chunk();
  EXPECT_TRUE(m.rnn_state().empty());
  EXPECT_EQ(check_chunk(m), "");
}

// The mirror layout (obs_dim 141, ppo.mirror_coef) carries a second state per env, h_m.
TEST(ExperienceLayout, MirrorLayoutCarriesTheMirrorStreamStateToo) {
  msg::ExperienceChunkV2 c;
  resize_chunk(c, ChunkShape{8, 4, kMirrorChunkObsDim, 3, 16});
  EXPECT_EQ(c.rnn_state().size(), 2u * 4 * 16);
  seal_chunk(c);
  EXPECT_EQ(check_chunk(c), "");
  EXPECT_EQ(chunk_payload_bytes(ChunkShape{8, 4, kMirrorChunkObsDim, 3, 16}) -
                chunk_payload_bytes(ChunkShape{8, 4, kMirrorChunkObsDim, 3, 0}),
            2u * 4 * 16 * sizeof(float));
  msg::ExperienceChunkV2 one_state = c;
  one_state.rnn_state().resize(4 * 16);
  seal_chunk(one_state);
  EXPECT_NE(check_chunk(one_state).find("'rnn_state' has 64 elements, expected 128"),
            std::string::npos);
  // The MLP policy has no state in either layout.
  resize_chunk(c, ChunkShape{8, 4, kMirrorChunkObsDim, 3, 0});
  EXPECT_TRUE(c.rnn_state().empty());
}

TEST(ExperienceLayout, HugeDimensionsAreRejectedBeforeMultiplying) {
  // 2^21 x 2^21 x 2^22 wraps a 64-bit size to 0: without the bound an empty chunk could
  // claim such a shape and pass the size checks.
  msg::ExperienceChunkV2 c;
  resize_chunk(c, ChunkShape{1, 1, 1, 1});
  c.num_steps(1u << 21);
  c.num_envs(1u << 21);
  c.obs_dim(1u << 22);
  EXPECT_NE(check_chunk(c).find("dimension above"), std::string::npos);
}

TEST(ExperienceLayout, FlagsMustBeBinary) {
  msg::ExperienceChunkV2 c = good_chunk();
  c.terminated()[0] = 2;
  seal_chunk(c);
  EXPECT_NE(check_chunk(c).find("0 or 1"), std::string::npos);
}

TEST(DepthFrameLayout, ChecksAndChecksum) {
  msg::DepthFrame f;
  resize_depth_frame(f, 480, 270);
  f.max_range_mm(10000);
  f.depth_mm()[5] = 1234;
  seal_depth_frame(f);
  EXPECT_EQ(check_depth_frame(f), "");
  f.depth_mm()[6] = 1;
  EXPECT_NE(check_depth_frame(f).find("checksum"), std::string::npos);
  f.depth_mm().pop_back();
  EXPECT_NE(check_depth_frame(f).find("expected 129600"), std::string::npos);
}

}  // namespace
}  // namespace navrl::messages
