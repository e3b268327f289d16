#pragma once
// What a trained policy needs to act, as the learner saves it: the POLICY blob (actor-critic
// and normalisers), the VAE it was trained with, and the run's configuration. Read from a
// learner checkpoint (latest.ckpt, best.ckpt: learner/checkpoint.h) or from a policy file
// (the slim form the learner writes for validation and that deploy/models/ commits); both
// are section containers (util/sections.h) with the same section names:
//   ppo         sections with "policy": the POLICY blob; in checkpoints and in the policy
//               files the learner writes, the whole PPO trainer state beside it (Adam,
//               normaliser counts, lr, RNG: learner/ppo.h), so a run can start from it.
//               A policy file's "policy" is PolicyFile::policy, which replaces the
//               trainer state's own weights (the weights' average with ppo.ema_decay)
//   policy_vae  the VAE model blob of the encoder version the policy was last trained with
//               (checkpoints before it only have "vae", the learner's current VAE)
//   vae         (checkpoints) VaeTrainer::checkpoint()
//   config      the run's effective configuration (YAML)
//   counters    (policy files) "key value" lines: iteration, versions, env steps, wall time

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace navrl::nets {

struct PolicyFile {
  std::vector<std::uint8_t> policy;     // POLICY blob
  std::vector<std::uint8_t> trainer;    // PpoTrainer::checkpoint(), or empty (policy only)
  std::vector<std::uint8_t> vae_model;  // VAE parameters (encoder + decoder)
  std::string config_yaml;
  std::map<std::string, double> counters;  // policy files only
};

// A policy file's bytes (ppo, policy_vae, config, counters).
std::vector<std::uint8_t> encode_policy_file(const PolicyFile& p);
// From a policy file or a learner checkpoint. Throws std::runtime_error naming `path` and
// what is missing or corrupt.
PolicyFile read_policy_file(const std::string& path);

}  // namespace navrl::nets
