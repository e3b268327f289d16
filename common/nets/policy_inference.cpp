#include "nets/policy_inference.h"

#include <torch/torch.h>

#include <algorithm>

#include "nets/net_blob.h"
#include "nets/policy.h"

namespace navrl::nets {

struct PolicyInference::Impl {
  PolicyNet net;
};

PolicyInference::PolicyInference(const std::vector<std::uint8_t>& blob)
    : impl_(std::make_unique<Impl>()) {
  load_module(*impl_->net, PolicyNetImpl::architecture(), blob);
  impl_->net->eval();
  const torch::Tensor ls = impl_->net->net->log_std.detach().contiguous();
  for (int i = 0; i < 3; ++i) log_std_[static_cast<std::size_t>(i)] = ls[i].item<float>();
}

PolicyInference::~PolicyInference() = default;

void PolicyInference::act(const float* obs, int n, float* mean, float* value) {
  torch::NoGradGuard no_grad;
  const torch::Tensor x = torch::from_blob(const_cast<float*>(obs), {n, kObsDim}, torch::kFloat32);
  const PolicyOutput out = impl_->net->forward(x);
  const torch::Tensor m = out.mean.contiguous();
  const torch::Tensor v = impl_->net->denormalize_value(out.value).contiguous();
  std::copy(m.data_ptr<float>(), m.data_ptr<float>() + m.numel(), mean);
  std::copy(v.data_ptr<float>(), v.data_ptr<float>() + v.numel(), value);
}

void set_torch_threads(int threads) { at::set_num_threads(std::max(1, threads)); }

}  // namespace navrl::nets
