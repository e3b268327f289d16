#pragma once
// What the learner learns and keeps, and checkpoints (DESIGN.md §6, §7, §9): the PPO
// trainer, the VAE and its fine-tuning job, the depth reservoir, the episode statistics,
// curriculum and run progress, the version counters and the learner's RNG. It knows no
// DDS: the loop (learner/learner.cpp) hands it the samples that passed admission and
// publishes the weights it produces.

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <string>

#include "config/config.h"
#include "depth_frame.h"
#include "episode_end.h"
#include "learner/depth_reservoir.h"
#include "learner/episode_stats.h"
#include "learner/iteration_report.h"
#include "learner/ppo.h"
#include "learner/run_progress.h"
#include "learner/vae_finetune.h"
#include "learner/vae_trainer.h"
#include "nets/policy_file.h"

namespace navrl::learner {

class TrainingState {
 public:
  explicit TrainingState(const Config& cfg);

  // The starting VAE: learner.vae, else the preset's reference (deploy/models/).
  void load_vae();
  // A checkpoint file's state (checkpoint.h); its wall time becomes the run's offset.
  void restore(const std::string& path);
  // A new run from a trained policy (learner.init_from: a policy file the learner wrote or
  // a checkpoint): the PPO trainer state, the VAE the policy was trained with, the level,
  // the counters and the levels passed; the VAE's Adam state and the depth reservoir start
  // afresh. Replaces load_vae().
  void init_from(const std::string& path);
  // Writes the checkpoint (atomically). A running VAE round must have finished first.
  void save(const std::string& path, double wall_s, bool vae_round_pending) const;

  // A restarted learner's versions must be newer than any a running actor holds.
  void adopt_versions(std::uint64_t max_policy, std::uint64_t max_encoder);

  // Records that passed admission (run, outcome and fields checked).
  void apply_episode(const msg::EpisodeEnd& e);
  void add_frame(const msg::DepthFrame& f);

  // One PPO update on `batch`, whose chunks' newest encoder version is `encoder_version`:
  // a new policy version, trained with that encoder.
  PpoStats update(const PpoBatch& batch, std::uint64_t encoder_version);
  // The encoder now published: its VAE is kept (with the one before it) so the policy can
  // be saved with the VAE it was trained with.
  void record_published_encoder();
  // The policy with its VAE and the run's configuration (nets/policy_file.h). With
  // ppo.ema_decay > 0 the policy is the weights' moving average (counter "ema_decay"),
  // paired with the VAE of the newest update: the average spans the encoder versions that
  // VAE fine-tuning made meanwhile (learner.vae_every 0 keeps one). In the encoded file the
  // average replaces the trainer state's weights (nets/policy_file.h), so --init-from
  // trains on from the policy that validation flew.
  nets::PolicyFile policy_file(double wall_s) const;
  // VAE fine-tuning (vae_finetune.h): due after this iteration? start a round; a finished
  // round (or, with wait, once it has) makes a new encoder version.
  bool vae_round_due() const { return finetune_.due(iteration_, reservoir_); }
  void start_vae_round() { finetune_.start(reservoir_, rng_); }
  std::optional<VaeLossValues> finish_vae_round(bool wait);
  bool vae_round_pending() const { return vae_round_pending_; }  // from the checkpoint
  // The curriculum after an update (run_progress.h); true if the level changed.
  bool update_curriculum(double wall_s) {
    return progress_.after_update(curriculum_, wall_s, env_steps_);
  }
  std::string stop_reason() const { return progress_.stop_reason(curriculum_, iteration_); }
  const RunProgress& progress() const { return progress_; }

  std::uint64_t iteration() const { return iteration_; }
  std::uint64_t policy_version() const { return policy_version_; }
  std::uint64_t encoder_version() const { return encoder_version_; }
  std::uint64_t env_steps() const { return env_steps_; }
  int level() const { return curriculum_.level(); }
  void set_level(int level) { curriculum_.set_level(level); }
  double wall_offset_s() const { return wall_offset_s_; }
  // The best validation score so far (learner/validation.h), checkpointed with the rest.
  void set_best_validation(double score, std::uint64_t iteration) {
    best_validation_ = score;
    best_validation_iteration_ = iteration;
  }
  double best_validation() const { return best_validation_; }
  std::uint64_t best_validation_iteration() const { return best_validation_iteration_; }

  std::vector<std::uint8_t> policy_blob() const { return ppo_.policy_blob(); }
  std::vector<std::uint8_t> encoder_blob() const { return vae_.encoder_blob(); }
  std::string encoder_architecture() const { return vae_.encoder_architecture(); }

  // The state's part of a report (counters, rates, curriculum, reservoir, VAE rounds).
  void fill(IterationReport& r) const;

 private:
  const Config& cfg_;
  PpoTrainer ppo_;
  VaeTrainer vae_;
  DepthReservoir reservoir_;
  VaeFinetuneJob finetune_;  // uses vae_: declared after it, so destroyed (joined) first
  ReturnByEncoder return_by_encoder_;
  EpisodeWindow window_;
  Curriculum curriculum_;
  RunProgress progress_;
  std::mt19937_64 rng_;  // reservoir replacement and VAE batch draws, in that order
  std::uint64_t iteration_ = 0, policy_version_ = 0, encoder_version_ = 0;
  std::uint64_t env_steps_ = 0, episodes_ = 0;
  bool vae_round_pending_ = false;
  double wall_offset_s_ = 0;                  // run time before this process (resumed runs)
  std::uint64_t policy_encoder_version_ = 0;  // the encoder the last update's chunks used
  double best_validation_ = -1;
  std::uint64_t best_validation_iteration_ = 0;
  std::map<std::uint64_t, std::vector<std::uint8_t>> vae_by_encoder_;  // model blobs
};

}  // namespace navrl::learner
