// The learner's checkpoint format: every part round-trips exactly, the counters text of the
// checkpoints written so far still parses, and damage is refused with a message that names
// what is wrong.
#include "learner/checkpoint.h"

#include <gtest/gtest.h>

#include "util/sections.h"

namespace navrl::learner {
namespace {

LearnerCheckpoint example() {
  LearnerCheckpoint c;
  LearnerCounters& n = c.counters;
  n.iteration = 120;
  n.policy_version = 121;
  n.encoder_version = 4;
  n.env_steps = 245760;
  n.episodes = 3021;
  n.vae_rounds = 2;
  n.frames_seen = 7777;
  n.reservoir_count = 3;
  n.reservoir_range_mm = 10000;
  n.vae_round_pending = true;
  n.level = 2;
  n.wall_s = 123.456789012345;  // hexfloat keeps every bit
  n.passed[0] = {42.5, 127000};
  n.passed[1] = {99.25, 201000};
  c.ppo = {1, 2, 3};
  c.vae = {4, 5};
  c.torch_rng = {6, 7, 8, 9};
  c.reservoir = std::vector<std::uint8_t>(3 * 8, 0xAB);
  c.rng = "12 34 56";
  c.episode_window = "0\n";
  c.curriculum = "2\n0\n";
  c.config_yaml = "run:\n  seed: 1\n";
  return c;
}

TEST(Checkpoint, EveryPartRoundTripsExactly) {
  const LearnerCheckpoint a = example();
  const LearnerCheckpoint b = decode_checkpoint(encode_checkpoint(a), "mem");
  EXPECT_EQ(b.counters.iteration, 120u);
  EXPECT_EQ(b.counters.policy_version, 121u);
  EXPECT_EQ(b.counters.encoder_version, 4u);
  EXPECT_EQ(b.counters.env_steps, 245760u);
  EXPECT_EQ(b.counters.episodes, 3021u);
  EXPECT_EQ(b.counters.vae_rounds, 2u);
  EXPECT_EQ(b.counters.frames_seen, 7777u);
  EXPECT_EQ(b.counters.reservoir_count, 3u);
  EXPECT_EQ(b.counters.reservoir_range_mm, 10000);
  EXPECT_TRUE(b.counters.vae_round_pending);
  EXPECT_EQ(b.counters.level, 2);
  EXPECT_EQ(b.counters.wall_s, a.counters.wall_s);
  ASSERT_EQ(b.counters.passed.size(), 2u);
  EXPECT_EQ(b.counters.passed.at(1).wall_s, 99.25);
  EXPECT_EQ(b.counters.passed.at(1).env_steps, 201000);
  EXPECT_EQ(b.ppo, a.ppo);
  EXPECT_EQ(b.vae, a.vae);
  EXPECT_EQ(b.torch_rng, a.torch_rng);
  EXPECT_EQ(b.reservoir, a.reservoir);
  EXPECT_EQ(b.rng, a.rng);
  EXPECT_EQ(b.episode_window, a.episode_window);
  EXPECT_EQ(b.curriculum, a.curriculum);
  EXPECT_EQ(b.config_yaml, a.config_yaml);
  EXPECT_EQ(encode_checkpoint(b), encode_checkpoint(a));
}

TEST(Checkpoint, CountersOfEarlierCheckpointsStillParse) {
  // The counters section as every learner so far wrote it (sorted keys, hexfloat).
  LearnerCheckpoint c = example();
  Sections s = unpack_sections(encode_checkpoint(c), "mem");
  s["counters"] = to_bytes(
      "encoder_version 0x1p+2\nenv_steps 0x1.ep+17\nepisodes 0x1.79ap+11\n"
      "frames_seen 0x1.e61p+12\niteration 0x1.ep+6\nlevel 0x1p+1\npassed_0_env_steps "
      "0x1.f018p+16\npassed_0_wall_s 0x1.54p+5\npolicy_version 0x1.e4p+6\nreservoir_count "
      "0x1.8p+1\nreservoir_range_mm 0x1.388p+13\nvae_round_pending 0x0p+0\nvae_rounds "
      "0x1p+1\nwall_s 0x1.edp+6\n");
  const LearnerCheckpoint b = decode_checkpoint(pack_sections(s), "old.ckpt");
  EXPECT_EQ(b.counters.iteration, 120u);
  EXPECT_EQ(b.counters.env_steps, 245760u);
  EXPECT_EQ(b.counters.passed.at(0).env_steps, 127000);
  EXPECT_EQ(b.counters.passed.at(0).wall_s, 42.5);
  EXPECT_EQ(b.counters.wall_s, 123.25);
  EXPECT_FALSE(b.counters.vae_round_pending);
}

TEST(Checkpoint, DamageIsRefusedNamingWhatIsWrong) {
  const std::vector<std::uint8_t> good = encode_checkpoint(example());
  auto message = [](const std::vector<std::uint8_t>& bytes) {
    try {
      decode_checkpoint(bytes, "run/checkpoints/latest.ckpt");
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  std::vector<std::uint8_t> cut(good.begin(), good.begin() + static_cast<long>(good.size() / 2));
  EXPECT_NE(message(cut).find("latest.ckpt"), std::string::npos) << message(cut);
  std::vector<std::uint8_t> flipped = good;
  flipped[flipped.size() - 3] ^= 0x40;
  EXPECT_NE(message(flipped), "accepted");

  Sections s = unpack_sections(good, "mem");
  s.erase("reservoir");
  EXPECT_NE(message(pack_sections(s)).find("reservoir"), std::string::npos);
  s = unpack_sections(good, "mem");
  s["counters"] = to_bytes("iteration 0x1p+2\n");
  EXPECT_NE(message(pack_sections(s)).find("counters lack 'policy_version'"), std::string::npos)
      << message(pack_sections(s));
  s["counters"] = to_bytes("iteration twelve\n");
  EXPECT_NE(message(pack_sections(s)).find("counter 'iteration' has the value 'twelve'"),
            std::string::npos);
}

TEST(Checkpoint, FileRoundTripAndMissingFile) {
  const std::string path = ::testing::TempDir() + "/navrl_ckpt_test.ckpt";
  write_checkpoint(path, example());
  EXPECT_EQ(read_checkpoint(path).counters.iteration, 120u);
  EXPECT_THROW(read_checkpoint(path + ".absent"), std::runtime_error);
}

}  // namespace
}  // namespace navrl::learner
