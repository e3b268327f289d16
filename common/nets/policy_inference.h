#pragma once
// Actor-side policy inference: a POLICY weights blob (nets/policy.h) in, action means and
// values out for raw observations. Torch-free header; runs on the calling thread.

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace navrl::nets {

// The architecture of POLICY weights blobs (nets/policy.h).
// v2: the raw state clip (obs_raw_clip) and rl_games' value clip.
inline constexpr const char* kPolicyArchitecture = "policy/77-256-128-64-3/state-norm-13/v2";

// The architecture of a policy with a GRU of `rnn_units` (nets/actor_critic.h); 0 gives
// kPolicyArchitecture.
std::string policy_architecture(int rnn_units);
// The GRU size of a policy architecture (0: the MLP), -1 if `arch` is not a policy's.
int policy_rnn_units(const std::string& arch);

class PolicyInference {
 public:
  // Any policy architecture (MLP or GRU, policy_rnn_units); throws BlobError (nets/
  // net_blob.h) for a blob that is not a policy.
  explicit PolicyInference(const std::vector<std::uint8_t>& blob);
  ~PolicyInference();
  PolicyInference(const PolicyInference&) = delete;
  PolicyInference& operator=(const PolicyInference&) = delete;

  // obs [n][77] raw -> mean [n][3], value [n] (un-normalised, the critic's estimate).
  // Recurrent policies need `hidden` [n][rnn_units()]: the state before this step in, the
  // state after it out (zeros start an episode). std::invalid_argument if it is missing.
  void act(const float* obs, int n, float* mean, float* value, float* hidden = nullptr);
  // The GRU's hidden size (0: the MLP policy, no state).
  int rnn_units() const { return rnn_units_; }
  // The state-independent log sigma of the policy [3].
  const std::array<float, 3>& log_std() const { return log_std_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::array<float, 3> log_std_{};
  int rnn_units_ = 0;
};

// libtorch intra-op threads of this process (actors use 1: one core each).
void set_torch_threads(int threads);

}  // namespace navrl::nets
