#pragma once
// One VAE fine-tuning round during RL (DESIGN.md §6): `vae_steps` Adam steps of the
// reconstruction loss plus the anchor term |mu_new - mu_old|^2 against the encoder the
// actors use now, on batches drawn from the depth reservoir. The batches are drawn when
// the round starts (from the learner's RNG, in order); the steps run in a background
// thread that owns the VaeTrainer until finish() joins it. Async mode lets PPO go on
// meanwhile; sync mode waits at once, so the encoder changes at a reproducible iteration.

#include <cstdint>
#include <future>
#include <map>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "config/config.h"
#include "learner/depth_reservoir.h"
#include "learner/vae_trainer.h"

namespace navrl::learner {

class VaeFinetuneJob {
 public:
  VaeFinetuneJob(VaeTrainer& vae, const LearnerConfig& cfg) : vae_(vae), cfg_(cfg) {}
  ~VaeFinetuneJob();  // waits for a running round
  VaeFinetuneJob(const VaeFinetuneJob&) = delete;
  VaeFinetuneJob& operator=(const VaeFinetuneJob&) = delete;

  // A round is due after every vae_every-th iteration once the reservoir holds a batch,
  // unless one is still running.
  bool due(std::uint64_t iteration, const DepthReservoir& reservoir) const;
  bool running() const { return job_.valid(); }

  // Freezes the anchor (the encoder the actors use now), draws the round's batches from
  // `reservoir` with `rng` and starts the steps in the background.
  void start(const DepthReservoir& reservoir, std::mt19937_64& rng);
  // The losses of the last step once the round is over (wait: block until it is); nullopt
  // while no round runs or (without wait) it is still running. Counts the round.
  std::optional<VaeLossValues> finish(bool wait);

  std::uint64_t rounds() const { return rounds_; }
  void set_rounds(std::uint64_t rounds) { rounds_ = rounds; }

 private:
  VaeTrainer& vae_;
  LearnerConfig cfg_;
  std::uint64_t rounds_ = 0;
  std::vector<float> batches_;  // read by the job: declared (so destroyed) around it
  std::future<VaeLossValues> job_;
};

// The policy's mean episode return per encoder version, so each round's effect on the
// policy shows in the log (DESIGN.md §6: the return before and after a round).
class ReturnByEncoder {
 public:
  void add(std::uint64_t encoder_version, double episode_return);
  // "12.3 (45 episodes)", or "-" without episodes of that version.
  std::string describe(std::uint64_t encoder_version) const;

 private:
  std::map<std::uint64_t, std::pair<double, std::uint64_t>> sums_;  // sum, count
};

}  // namespace navrl::learner
