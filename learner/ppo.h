#pragma once
// PPO with rl_games semantics (DESIGN.md §7, thesis §6.3): GAE with timeout bootstrapping,
// the clipped surrogate, clipped value loss, bounds loss, KL-adaptive learning rate, running
// normalisation of states and values whose statistics travel with the policy weights.
// Torch-free header (pimpl); the loss terms on tensors are in learner/ppo_loss.h.

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "config/config.h"
#include "nets/running_stats.h"
#include "sim/observation_layout.h"

namespace navrl::learner {

// GAE(gamma, lambda) over one chunk, arrays [T][B] row-major, last_value [B] = V(o_T).
// rl_games semantics for episode ends: a timeout (truncated) is not a true end, so the
// reward is bootstrapped with gamma * V(o_t) (the value of the last observation before the
// reset stands in for the lost final observation); a collision / out of bounds (terminated)
// is not bootstrapped. In both cases the recursion does not cross into the next episode.
// returns = advantages + values.
void compute_gae(int T, int B, const float* value, const float* reward,
                 const std::uint8_t* terminated, const std::uint8_t* truncated,
                 const float* last_value, double gamma, double lambda, float* advantages,
                 float* returns);

// rl_games' AdaptiveScheduler: divide by 1.5 when kl > 2 threshold, multiply by 1.5 when
// kl < threshold / 2, bounded by [lr_min, lr_max].
double adaptive_lr(double lr, double kl, const PpoConfig& cfg);

// rl_games' value normaliser in train mode (prepare_dataset): `values` first update the
// statistics, then are normalised with them, (v - mean) / sqrt(var + 1e-5), clipped to
// +-clip. Called for the old values, then for the returns.
std::vector<float> update_and_normalize(nets::RunningStats& stats, const std::vector<float>& values,
                                        double clip);

// One iteration's transitions, flattened (N rows). Recurrent batches (rnn_units > 0) are
// sequence-major: sequence s (one env's seq_len steps of one chunk) is rows
// [s * seq_len, (s + 1) * seq_len), its start state rnn_h0[s], and `reset` marks the rows
// before which the state is zeroed (an episode ended at the previous step).
struct PpoBatch {
  std::size_t size() const { return old_log_prob.size(); }
  void clear();
  int rnn_units = 0;       // H (0: MLP rows in chunk order)
  int seq_len = 0;         // T of each sequence (recurrent)
  std::vector<float> obs;  // [N][77] raw
  // ppo.mirror_coef > 0: the mirror image of each row's observation, [M s | z_m] (z_m the
  // latent of the image flipped left-right; sim/observation_layout.h); else empty.
  std::vector<float> obs_mirror;    // [N][77] raw
  std::vector<float> action;        // [N][3]
  std::vector<float> old_mu;        // [N][3]
  std::vector<float> old_log_std;   // [N][3]
  std::vector<float> old_log_prob;  // [N]
  std::vector<float> old_value;     // [N] un-normalised
  std::vector<float> advantage;     // [N]
  std::vector<float> returns;       // [N] un-normalised
  std::vector<float> rnn_h0;        // [N / seq_len][H] recurrent
  // Recurrent with ppo.mirror_coef > 0: each sequence's start state on the mirror images (the
  // actor runs the policy on them too); else empty.
  std::vector<float> rnn_h0_mirror;  // [N / seq_len][H]
  std::vector<std::uint8_t> reset;   // [N] recurrent
};

struct PpoStats {
  double actor_loss = 0, critic_loss = 0, bounds_loss = 0, entropy = 0;
  double kl = 0;              // mean KL(new || reference) over the last mini-epoch
  double kl_first_epoch = 0;  // the same over the first (always against the behaviour policy)
  // KL(learner's policy before the update || behaviour policy) over the whole batch: what the
  // policy lag (and any actor/learner mismatch) contributes to kl_first_epoch. The exact KL
  // (no rl_games guards): 0 up to float rounding in sync mode.
  double kl_behaviour = 0;
  double clip_fraction = 0;
  // The gradient's norm before ppo.grad_norm clips it, mean over the update's minibatches;
  // and the share of it on the recurrent weights (GRU cell and the first layer's state
  // columns: frozen ones too, whose gradient still counts in the clipped norm; 0: MLP).
  double grad_norm = 0, grad_norm_recurrent = 0;
  // ppo.mirror_coef: mean over the last mini-epoch of sum_dims (mu(M o) - M_a mu(o))^2, the
  // policy's asymmetry as the env flies it (means clipped to [-1, 1]; recurrent: each
  // sequence from its stored start state, the mirror images from theirs); 0 when off.
  double mirror_loss = 0;
  // Per action (forward, vertical, yaw rate): sigma after the update, and the mean |mu| of the
  // last mini-epoch. The env clips actions to [-1, 1], so a |mu| well above 1 is an action the
  // policy saturates, whose sigma no longer changes the flight (and the entropy bonus can grow
  // it unopposed).
  std::array<double, 3> sigma{};
  std::array<double, 3> mean_abs_mu{};
  double lr = 0;  // after the update
  double update_s = 0;
  int minibatches = 0;
};

class PpoTrainer {
 public:
  // rnn_units > 0: the recurrent policy (policy.recurrent gru, nets/actor_critic.h), trained
  // by BPTT over each batch sequence from its stored start state (rl_games' seq_length).
  // symmetric (policy.symmetric): PPO trains the symmetrised policy, mean
  // (mu(o) + S mu(M o)) / 2 and value (V(o) + V(M o)) / 2, which the actors act with; batches
  // carry the mirror images (obs_mirror, rnn_h0_mirror). std::invalid_argument with the
  // mirror loss, which has nothing to pull on a policy symmetric by construction.
  PpoTrainer(const PpoConfig& cfg, std::uint64_t seed, int rnn_units = 0, bool symmetric = false);
  ~PpoTrainer();
  PpoTrainer(const PpoTrainer&) = delete;
  PpoTrainer& operator=(const PpoTrainer&) = delete;

  // Updates the normalisers with the batch (states; returns), then mini_epochs passes of
  // minibatches (recurrent: of whole sequences, minibatch / seq_len of them). Reproducible
  // for a given seed and batch sequence. std::invalid_argument for a batch of another kind
  // (recurrent or not, H, sequence length).
  PpoStats update(const PpoBatch& batch);
  // The policy with current normaliser statistics (WeightsKind POLICY).
  std::vector<std::uint8_t> policy_blob() const;
  // The same with the moving average of the weights (ppo.ema_decay) in place of the trained
  // ones, the normalisers' statistics current; policy_blob() while the average is off or has
  // seen no update yet. The average starts at the weights after the first update.
  std::vector<std::uint8_t> averaged_policy_blob() const;
  std::string architecture() const;
  int rnn_units() const;
  double lr() const;

  // Networks, optimiser, normalisers, lr, RNG state and the weights' average; bit-exact
  // round trip. A checkpoint without an average (written with the average off) restarts it.
  std::vector<std::uint8_t> checkpoint() const;
  void restore(const std::vector<std::uint8_t>& bytes);
  // Recurrent trainer from an MLP policy's checkpoint (a warm start): its trunk, heads,
  // log sigma, normalisers, lr and Adam moments, with the first layer's GRU-state columns
  // zero, so the new policy acts exactly as the MLP one until training moves them; the GRU
  // keeps its seeded initialisation and fresh Adam state. std::invalid_argument for a
  // non-recurrent trainer or a recurrent checkpoint.
  void restore_from_mlp(const std::vector<std::uint8_t>& mlp_checkpoint);
  // Raises each action's sigma to at least `at_least` (> 0), in the trained weights and in
  // their moving average; Adam's moments stay. Returns the sigmas before.
  std::array<double, kActionDim> raise_sigma(double at_least);

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace navrl::learner
