#pragma once
// The actor-critic of thesis §5.1.3 (figure 5.3), libtorch: a shared MLP 77 -> 256 -> 128 ->
// 64 with ELU, a Gaussian policy head (linear mean, state-independent log sigma parameter)
// and a linear value head. Actions are clipped to [-1, 1] by the env, not by the network.
//
// Recurrent (rnn_units H > 0, policy.recurrent: gru): a GRU cell reads the normalised
// observation x_t and its state h_t = GRU(x_t, h_{t-1}) enters the MLP beside x_t, so the
// trunk is (77 + H) -> 256 -> 128 -> 64. This is rl_games' `rnn: before_mlp: true` with the
// observation concatenated (its concat_input) and one layer shared by actor and critic, as
// the thesis shares one trunk. The skip path means a GRU policy whose h-columns of the first
// layer are zero acts exactly as the MLP policy with the same weights.
// Includes <torch/torch.h>: keep it out of widely included headers.

#include <torch/torch.h>

#include <string>

#include "sim/observation_layout.h"

namespace navrl::nets {

struct PolicyOutput {
  torch::Tensor mean;     // [N, 3]
  torch::Tensor log_std;  // [3]
  torch::Tensor value;    // [N, 1]
};

struct ActorCriticImpl : torch::nn::Module {
  explicit ActorCriticImpl(double initial_log_std = 0.0, int rnn_units = 0);
  // obs: [N, 77], already normalised by the learner's statistics. MLP only.
  PolicyOutput forward(const torch::Tensor& obs);
  // One recurrent step: obs [N, 77] normalised, h [N, H] the state before it; the new state
  // is written to *h_out [N, H].
  PolicyOutput step(const torch::Tensor& obs, const torch::Tensor& h, torch::Tensor* h_out);
  // BPTT over S sequences of T steps: obs [T*S, 77] in [t][s] order, h0 [S, H], reset [T*S]
  // (1: the state is zeroed before that step, a new episode). Outputs in the same order.
  PolicyOutput sequence(const torch::Tensor& obs, const torch::Tensor& h0,
                        const torch::Tensor& reset);
  int rnn_units() const { return rnn_units_; }
  std::string architecture() const {
    return rnn_units_ > 0 ? "actor_critic/gru" + std::to_string(rnn_units_) + "-77+" +
                                std::to_string(rnn_units_) + "-256-128-64-3"
                          : "actor_critic/77-256-128-64-3";
  }

  torch::nn::GRUCell gru{nullptr};
  torch::nn::Sequential trunk{nullptr};
  torch::nn::Linear mu_head{nullptr}, value_head{nullptr};
  torch::Tensor log_std;

 private:
  PolicyOutput heads(const torch::Tensor& features);
  int rnn_units_ = 0;
};
TORCH_MODULE(ActorCritic);

// Log density of `action` under N(mean, exp(log_std)^2), summed over the action dims: [N].
torch::Tensor gaussian_log_prob(const torch::Tensor& mean, const torch::Tensor& log_std,
                                const torch::Tensor& action);

}  // namespace navrl::nets
