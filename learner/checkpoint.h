#pragma once
// The learner's checkpoint file, <run>/checkpoints/latest.ckpt (DESIGN.md §9): everything a
// resumed run needs to go on bit for bit in sync mode. A sections container
// (util/sections.h, CRC per section) holding
//   ppo             PpoTrainer::checkpoint(): actor-critic, Adam, normalisers, lr, shuffle RNG
//   vae             VaeTrainer::checkpoint(): VAE, Adam, step count
//   policy_vae      the VAE model blob of the encoder version the policy was last trained
//                   with (nets/policy_file.h; absent in checkpoints before it)
//   counters        LearnerCounters as "key value" lines (hexfloat)
//   rng             the learner's std::mt19937_64 (reservoir and VAE batch draws), as text
//   torch_rng       libtorch's default CPU generator (the VAE's reparametrisation noise)
//   reservoir       the depth reservoir's frames, uint16 [count][H*W]
//   episode_window  EpisodeWindow::serialize(); curriculum: Curriculum::serialize()
//   config          the run's effective configuration (YAML); navrl eval reads it too
// Torch- and DDS-free: the trainers hand over their parts as bytes.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace navrl::learner {

struct LevelPassed {
  double wall_s = 0;     // run time when the level passed its promotion rule [s]
  double env_steps = 0;  // env steps by then
};

struct LearnerCounters {
  std::uint64_t iteration = 0, policy_version = 0, encoder_version = 0;
  std::uint64_t env_steps = 0, episodes = 0, vae_rounds = 0;
  std::uint64_t frames_seen = 0;  // depth frames offered to the reservoir
  std::size_t reservoir_count = 0;
  std::uint16_t reservoir_range_mm = 10000;
  bool vae_round_pending = false;            // an async round was due when the checkpoint was taken
  std::uint64_t policy_encoder_version = 0;  // the encoder of the last update's chunks
  double best_validation = -1;               // best validation score so far (-1: none)
  std::uint64_t best_validation_iteration = 0;
  int level = 0;
  double wall_s = 0;  // run time at the checkpoint [s]
  std::map<int, LevelPassed> passed;
};

struct LearnerCheckpoint {
  LearnerCounters counters;
  std::vector<std::uint8_t> ppo, vae, policy_vae, torch_rng, reservoir;
  std::string rng, episode_window, curriculum, config_yaml;
};

std::vector<std::uint8_t> encode_checkpoint(const LearnerCheckpoint& c);
// Throws std::runtime_error (SectionsError for a corrupt container) naming `what` and the
// section or counter that is missing or malformed.
LearnerCheckpoint decode_checkpoint(const std::vector<std::uint8_t>& bytes,
                                    const std::string& what);

// Atomic (temporary file, fsync, rename): a crash never leaves a torn checkpoint.
void write_checkpoint(const std::string& path, const LearnerCheckpoint& c);
// Throws std::runtime_error for a missing or unreadable file, or as decode_checkpoint.
LearnerCheckpoint read_checkpoint(const std::string& path);

}  // namespace navrl::learner
