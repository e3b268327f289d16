#include "nets/policy_inference.h"

#include <torch/torch.h>

#include <algorithm>
#include <cstdlib>
#include <stdexcept>

#include "nets/net_blob.h"
#include "nets/policy.h"
#include "nets/policy_weights.h"

namespace navrl::nets {

std::string policy_architecture(int rnn_units) {
  if (rnn_units <= 0) return kPolicyArchitecture;
  const std::string h = std::to_string(rnn_units);
  return "policy/gru" + h + "-77+" + h + "-256-128-64-3/state-norm-13/v2";
}

int policy_rnn_units(const std::string& arch) {
  if (arch == kPolicyArchitecture) return 0;
  const std::string prefix = "policy/gru";
  if (arch.rfind(prefix, 0) != 0) return -1;
  const int h = std::atoi(arch.c_str() + prefix.size());
  return h > 0 && arch == policy_architecture(h) ? h : -1;
}

namespace {
// The network of a policy blob, built for the architecture the blob names.
PolicyNet policy_net_of(const std::vector<std::uint8_t>& blob) {
  const std::string arch = blob_architecture(blob);
  const int h = policy_rnn_units(arch);
  if (h < 0) {
    throw BlobError("weights blob has architecture '" + arch + "', expected a policy ('" +
                    kPolicyArchitecture + "' or '" + policy_architecture(64) +
                    "' with any GRU size)");
  }
  PolicyNet net(0.0, h);
  load_module(*net, net->architecture(), blob);
  return net;
}
}  // namespace

struct PolicyInference::Impl {
  PolicyNet net{nullptr};
};

PolicyInference::PolicyInference(const std::vector<std::uint8_t>& blob)
    : impl_(std::make_unique<Impl>()) {
  impl_->net = policy_net_of(blob);
  impl_->net->eval();
  rnn_units_ = impl_->net->rnn_units();
  const torch::Tensor ls = impl_->net->net->log_std.detach().contiguous();
  for (int i = 0; i < 3; ++i) log_std_[static_cast<std::size_t>(i)] = ls[i].item<float>();
}

PolicyInference::~PolicyInference() = default;

void PolicyInference::act(const float* obs, int n, float* mean, float* value, float* hidden) {
  torch::NoGradGuard no_grad;
  const torch::Tensor x = torch::from_blob(const_cast<float*>(obs), {n, kObsDim}, torch::kFloat32);
  PolicyOutput out;
  if (rnn_units_ > 0) {
    if (hidden == nullptr) {
      throw std::invalid_argument("PolicyInference::act: a recurrent policy (GRU of " +
                                  std::to_string(rnn_units_) + ") needs its hidden state");
    }
    const torch::Tensor h = torch::from_blob(hidden, {n, rnn_units_}, torch::kFloat32);
    torch::Tensor h_new;
    out = impl_->net->step(x, h, &h_new);
    const torch::Tensor hc = h_new.contiguous();
    std::copy(hc.data_ptr<float>(), hc.data_ptr<float>() + hc.numel(), hidden);
  } else {
    out = impl_->net->forward(x);
  }
  const torch::Tensor m = out.mean.contiguous();
  const torch::Tensor v = impl_->net->denormalize_value(out.value).contiguous();
  std::copy(m.data_ptr<float>(), m.data_ptr<float>() + m.numel(), mean);
  std::copy(v.data_ptr<float>(), v.data_ptr<float>() + v.numel(), value);
}

namespace {

std::vector<float> values(const torch::Tensor& t) {
  const torch::Tensor c = t.detach().to(torch::kFloat32).contiguous();
  return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}

FoldedLinear linear(const torch::nn::Linear& l) {
  FoldedLinear f;
  f.out_features = static_cast<int>(l->options.out_features());
  f.in_features = static_cast<int>(l->options.in_features());
  f.weight = values(l->weight);
  f.bias = values(l->bias);
  return f;
}

// Rows [gate * H, (gate + 1) * H) of a GRU cell's stacked weights (gates r, z, n).
FoldedLinear gru_gate(const torch::Tensor& weight, const torch::Tensor& bias, int gate, int H) {
  FoldedLinear f;
  f.out_features = H;
  f.in_features = static_cast<int>(weight.size(1));
  f.weight = values(weight.narrow(0, gate * H, H));
  f.bias = values(bias.narrow(0, gate * H, H));
  return f;
}

}  // namespace

PolicyWeights read_policy_weights(const std::vector<std::uint8_t>& blob) {
  torch::NoGradGuard no_grad;
  PolicyNet net = policy_net_of(blob);
  PolicyWeights w;
  w.rnn_units = net->rnn_units();
  if (w.rnn_units > 0) {
    const torch::nn::GRUCell& gru = net->net->gru;
    for (int g = 0; g < 3; ++g) {
      w.gru_x[static_cast<std::size_t>(g)] = gru_gate(gru->weight_ih, gru->bias_ih, g, w.rnn_units);
      w.gru_h[static_cast<std::size_t>(g)] = gru_gate(gru->weight_hh, gru->bias_hh, g, w.rnn_units);
    }
  }
  // trunk = Linear, ELU, Linear, ELU, Linear, ELU (nets/actor_critic.cpp)
  for (std::size_t i = 0; i < w.trunk.size(); ++i) {
    w.trunk[i] = linear(torch::nn::Linear(
        std::dynamic_pointer_cast<torch::nn::LinearImpl>(net->net->trunk->ptr(2 * i))));
  }
  w.mu_head = linear(net->net->mu_head);
  w.value_head = linear(net->net->value_head);
  const std::vector<float> ls = values(net->net->log_std);
  std::copy(ls.begin(), ls.end(), w.log_std.begin());
  w.obs_raw_clip = net->obs_raw_clip.item<float>();
  w.obs_clip = net->obs_clip.item<float>();
  w.obs_mean = values(net->obs_mean);
  w.obs_std = values(net->obs_std);
  w.value_mean = net->value_mean.item<float>();
  w.value_std = net->value_std.item<float>();
  return w;
}

void set_torch_threads(int threads) { at::set_num_threads(std::max(1, threads)); }

}  // namespace navrl::nets
