#pragma once
// Actor-side policy inference: a POLICY weights blob (nets/policy.h) in, action means and
// values out for raw observations. Torch-free header; runs on the calling thread.

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

namespace navrl::nets {

// The architecture of POLICY weights blobs (nets/policy.h).
// v2: the raw state clip (obs_raw_clip) and rl_games' value clip.
inline constexpr const char* kPolicyArchitecture = "policy/77-256-128-64-3/state-norm-13/v2";

class PolicyInference {
 public:
  // Throws BlobError (nets/net_blob.h) for a blob of another architecture.
  explicit PolicyInference(const std::vector<std::uint8_t>& blob);
  ~PolicyInference();
  PolicyInference(const PolicyInference&) = delete;
  PolicyInference& operator=(const PolicyInference&) = delete;

  // obs [n][77] raw -> mean [n][3], value [n] (un-normalised, the critic's estimate).
  void act(const float* obs, int n, float* mean, float* value);
  // The state-independent log sigma of the policy [3].
  const std::array<float, 3>& log_std() const { return log_std_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::array<float, 3> log_std_{};
};

// libtorch intra-op threads of this process (actors use 1: one core each).
void set_torch_threads(int threads);

}  // namespace navrl::nets
