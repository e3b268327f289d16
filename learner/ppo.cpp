#include "learner/ppo.h"

#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <sstream>
#include <stdexcept>

#include "learner/ppo_loss.h"
#include "nets/net_blob.h"
#include "nets/policy.h"
#include "nets/running_stats.h"
#include "sim/observation_layout.h"
#include "util/sections.h"

namespace navrl::learner {

void compute_gae(int T, int B, const float* value, const float* reward,
                 const std::uint8_t* terminated, const std::uint8_t* truncated,
                 const float* last_value, double gamma, double lambda, float* advantages,
                 float* returns) {
  for (int b = 0; b < B; ++b) {
    double next_adv = 0;
    double next_value = last_value[b];
    for (int t = T - 1; t >= 0; --t) {
      const int i = t * B + b;
      const bool done = terminated[i] || truncated[i];
      const double not_done = done ? 0.0 : 1.0;
      const double r = reward[i] + (truncated[i] ? gamma * value[i] : 0.0);
      const double delta = r + gamma * next_value * not_done - value[i];
      next_adv = delta + gamma * lambda * not_done * next_adv;
      advantages[i] = static_cast<float>(next_adv);
      returns[i] = static_cast<float>(next_adv + value[i]);
      next_value = value[i];
    }
  }
}

double adaptive_lr(double lr, double kl, const PpoConfig& cfg) {
  if (kl > 2.0 * cfg.kl_threshold) lr = std::max(lr / 1.5, cfg.lr_min);
  if (kl < 0.5 * cfg.kl_threshold) lr = std::min(lr * 1.5, cfg.lr_max);
  return lr;
}

void PpoBatch::clear() {
  for (auto* v : {&obs, &obs_mirror, &action, &old_mu, &old_log_std, &old_log_prob, &old_value,
                  &advantage, &returns, &rnn_h0, &rnn_h0_mirror}) {
    v->clear();
  }
  reset.clear();
  rnn_units = seq_len = 0;
}

PpoLossTerms ppo_loss(const torch::Tensor& log_prob, const torch::Tensor& old_log_prob,
                      const torch::Tensor& advantage, const torch::Tensor& value,
                      const torch::Tensor& old_value, const torch::Tensor& returns,
                      const torch::Tensor& mu, const torch::Tensor& log_std, const PpoConfig& cfg) {
  PpoLossTerms t;
  const torch::Tensor ratio = torch::exp(log_prob - old_log_prob);
  const torch::Tensor surr1 = advantage * ratio;
  const torch::Tensor surr2 = advantage * ratio.clamp(1.0 - cfg.clip, 1.0 + cfg.clip);
  t.actor = torch::max(-surr1, -surr2).mean();
  t.clip_fraction = ((ratio - 1.0).abs() > cfg.clip).to(torch::kFloat32).mean();
  const torch::Tensor loss_unclipped = (value - returns).pow(2);
  if (cfg.clip_value) {
    const torch::Tensor clipped = old_value + (value - old_value).clamp(-cfg.clip, cfg.clip);
    t.critic = torch::max(loss_unclipped, (clipped - returns).pow(2)).mean();
  } else {
    t.critic = loss_unclipped.mean();
  }
  const double b = cfg.bounds_soft;
  t.bounds = ((mu - b).clamp_min(0.0).pow(2) + (mu + b).clamp_max(0.0).pow(2)).sum(-1).mean();
  t.entropy = nets::gaussian_entropy(log_std).mean();
  t.total = t.actor + 0.5 * cfg.critic_coef * t.critic - cfg.entropy_coef * t.entropy +
            cfg.bounds_coef * t.bounds;
  return t;
}

namespace {
constexpr double kNormEpsilon = 1e-5;  // rl_games RunningMeanStd: (x - mean) / sqrt(var + eps)
}

std::vector<float> update_and_normalize(nets::RunningStats& stats, const std::vector<float>& values,
                                        double clip) {
  stats.add(values.data(), values.size(), 1);
  const double mean = stats.mean(0), sd = std::sqrt(stats.var(0) + kNormEpsilon);
  std::vector<float> out(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    out[i] = static_cast<float>(std::clamp((values[i] - mean) / sd, -clip, clip));
  }
  return out;
}

struct PpoTrainer::Impl {
  Impl(const PpoConfig& c, std::uint64_t seed, int rnn_units)
      : cfg(c),
        net(c.initial_log_std, rnn_units),
        adam(net->parameters(), torch::optim::AdamOptions(c.lr)),
        obs_stats(kStateDim),
        value_stats(1),
        lr(c.lr),
        rng(seed) {
    sync_buffers();
  }

  // Copies the running statistics into the network's buffers (what travels to actors).
  void sync_buffers() {
    torch::NoGradGuard no_grad;
    for (int i = 0; i < kStateDim; ++i) {
      net->obs_mean[i] = obs_stats.mean(static_cast<std::size_t>(i));
      net->obs_std[i] = std::sqrt(obs_stats.var(static_cast<std::size_t>(i)) + kNormEpsilon);
    }
    net->obs_clip[0] = cfg.obs_clip;
    net->obs_raw_clip[0] = cfg.obs_raw_clip;
    if (cfg.normalize_value) {
      net->value_mean[0] = value_stats.mean(0);
      net->value_std[0] = std::sqrt(value_stats.var(0) + kNormEpsilon);
    }
  }

  // rl_games' model runs its input normaliser in train mode during the first mini-epoch:
  // each minibatch's (raw-clipped) states update the statistics before they normalise it.
  void update_obs_stats(const torch::Tensor& obs_minibatch) {
    const double raw = cfg.obs_raw_clip;
    const torch::Tensor state =
        obs_minibatch.narrow(1, 0, kStateDim).clamp(-raw, raw).to(torch::kFloat64);
    const torch::Tensor mean = state.mean(0).contiguous();
    const torch::Tensor var =
        state.size(0) > 1 ? state.var(0, /*unbiased=*/true).contiguous() : torch::zeros_like(mean);
    obs_stats.add_moments(static_cast<double>(state.size(0)), mean.data_ptr<double>(),
                          var.data_ptr<double>());
    sync_buffers();
  }

  // ppo.ema_decay: the average of each parameter, in net->parameters() order.
  void update_average() {
    if (cfg.ema_decay <= 0) return;
    torch::NoGradGuard no_grad;
    const std::vector<torch::Tensor> params = net->parameters();
    if (average.empty()) {
      for (const torch::Tensor& p : params) average.push_back(p.detach().clone());
      return;
    }
    for (std::size_t i = 0; i < params.size(); ++i) {
      average[i].mul_(cfg.ema_decay).add_(params[i].detach(), 1.0 - cfg.ema_decay);
    }
  }

  // The network saved with `weights` in place of its parameters, which are put back.
  std::vector<std::uint8_t> save_with(const std::vector<torch::Tensor>& weights) {
    torch::NoGradGuard no_grad;
    std::vector<torch::Tensor> params = net->parameters();
    std::vector<torch::Tensor> trained;
    for (std::size_t i = 0; i < params.size(); ++i) {
      trained.push_back(params[i].detach().clone());
      params[i].copy_(weights[i]);
    }
    std::vector<std::uint8_t> blob = nets::save_module(*net, net->architecture());
    for (std::size_t i = 0; i < params.size(); ++i) params[i].copy_(trained[i]);
    return blob;
  }

  // The trunk's first layer: [observation columns | GRU-state columns] for a GRU policy.
  torch::Tensor& first_layer_weight() {
    return std::dynamic_pointer_cast<torch::nn::LinearImpl>(net->net->trunk->ptr(0))->weight;
  }

  // The gradient's norm over the recurrent weights (0 for the MLP).
  double recurrent_grad_norm() {
    const int units = net->rnn_units();
    if (units == 0) return 0;
    double sq = 0;
    for (const torch::Tensor& p : net->net->gru->parameters()) {
      if (p.grad().defined()) sq += p.grad().pow(2).sum().item<double>();
    }
    const torch::Tensor g = first_layer_weight().grad();
    if (g.defined()) sq += g.narrow(1, kObsDim, units).pow(2).sum().item<double>();
    return std::sqrt(sq);
  }

  // ppo.rnn_lr_scale's weights: the GRU cell's and the first layer's h-columns, the latter
  // a view into the weight they share with the observation columns. Empty for an MLP.
  std::vector<torch::Tensor> recurrent_weights() {
    const int units = net->rnn_units();
    if (units == 0) return {};
    std::vector<torch::Tensor> w = net->net->gru->parameters();
    w.push_back(first_layer_weight().narrow(1, kObsDim, units));
    return w;
  }

  // Keeps rnn_lr_scale of the step Adam just took on the recurrent weights, from `before`.
  // Adam's moments do not depend on the lr, so this is exactly a smaller lr for them alone,
  // columns of a shared tensor included (an optimizer param group could not split those).
  void scale_recurrent_step(const std::vector<torch::Tensor>& before) {
    torch::NoGradGuard no_grad;
    const std::vector<torch::Tensor> now = recurrent_weights();
    for (std::size_t i = 0; i < now.size(); ++i) {
      torch::Tensor p = now[i];
      p.sub_(before[i]).mul_(cfg.rnn_lr_scale).add_(before[i]);
    }
  }

  void set_lr(double v) {
    lr = v;
    for (auto& group : adam.param_groups()) {
      static_cast<torch::optim::AdamOptions&>(group.options()).lr(v);
    }
  }

  PpoConfig cfg;
  nets::PolicyNet net;
  torch::optim::Adam adam;
  nets::RunningStats obs_stats, value_stats;
  double lr;
  std::mt19937_64 rng;
  std::vector<torch::Tensor> average;  // empty: off, or no update yet
  bool symmetric = false;              // policy.symmetric
};

PpoTrainer::PpoTrainer(const PpoConfig& cfg, std::uint64_t seed, int rnn_units, bool symmetric) {
  if (symmetric && cfg.mirror_coef > 0) {
    throw std::invalid_argument(
        "ppo.mirror_coef " + std::to_string(cfg.mirror_coef) +
        " with policy.symmetric: the symmetrised policy is symmetric by construction, so the "
        "mirror loss has nothing to pull on; expected ppo.mirror_coef 0 or policy.symmetric "
        "false");
  }
  torch::manual_seed(seed);  // seeded initialisation
  impl_ = std::make_unique<Impl>(cfg, seed, rnn_units);
  impl_->symmetric = symmetric;
}

PpoTrainer::~PpoTrainer() = default;

std::string PpoTrainer::architecture() const { return impl_->net->architecture(); }

int PpoTrainer::rnn_units() const { return impl_->net->rnn_units(); }

namespace {
// A batch the trainer can take: recurrent or not as the policy is, whole sequences, and
// with the mirror loss on the rows' mirror images.
void check_batch(const PpoBatch& b, int rnn_units, bool mirror) {
  const std::string what = "PPO batch of " + std::to_string(b.size()) + " rows";
  if (mirror && b.obs_mirror.size() != b.obs.size()) {
    throw std::invalid_argument(what + " has " + std::to_string(b.obs_mirror.size()) +
                                " mirrored observation values, expected " +
                                std::to_string(b.obs.size()) + " (ppo.mirror_coef > 0)");
  }
  if (b.rnn_units != rnn_units) {
    throw std::invalid_argument(what + " has rnn_units " + std::to_string(b.rnn_units) +
                                ", the policy " + std::to_string(rnn_units));
  }
  if (rnn_units == 0) return;
  const std::size_t T = static_cast<std::size_t>(std::max(0, b.seq_len));
  if (T == 0 || b.size() % T != 0 || b.reset.size() != b.size() ||
      b.rnn_h0.size() != b.size() / T * static_cast<std::size_t>(rnn_units)) {
    throw std::invalid_argument(what + ": expected whole sequences of seq_len " +
                                std::to_string(b.seq_len) + ", a reset flag per row and " +
                                std::to_string(rnn_units) + " start-state values per sequence");
  }
  if (mirror && b.rnn_h0_mirror.size() != b.rnn_h0.size()) {
    throw std::invalid_argument(what + " has " + std::to_string(b.rnn_h0_mirror.size()) +
                                " mirror start-state values, expected " +
                                std::to_string(b.rnn_h0.size()) + " (ppo.mirror_coef > 0)");
  }
}
}  // namespace

double PpoTrainer::lr() const { return impl_->lr; }

std::array<double, kActionDim> PpoTrainer::raise_sigma(double at_least) {
  if (!(at_least > 0)) {
    throw std::invalid_argument("raise_sigma: the least sigma must be > 0, got " +
                                std::to_string(at_least));
  }
  Impl& m = *impl_;
  torch::NoGradGuard no_grad;
  torch::Tensor& log_std = m.net->net->log_std;
  std::array<double, kActionDim> before{};
  for (int k = 0; k < kActionDim; ++k) before[k] = std::exp(log_std[k].item<double>());
  const double floor = std::log(at_least);
  log_std.clamp_min_(floor);
  // The average holds the parameters in net->parameters() order; log_std is among them.
  const std::vector<torch::Tensor> params = m.net->parameters();
  for (std::size_t i = 0; i < params.size() && i < m.average.size(); ++i) {
    if (params[i].is_same(log_std)) m.average[i].clamp_min_(floor);
  }
  return before;
}

PpoStats PpoTrainer::update(const PpoBatch& batch) {
  Impl& m = *impl_;
  const auto t0 = std::chrono::steady_clock::now();
  const auto n = static_cast<std::int64_t>(batch.size());
  PpoStats stats;
  if (n == 0) return stats;
  const bool mirror = m.cfg.mirror_coef > 0;
  // The batch carries each row's mirror image (and a GRU's start state on it) for the mirror
  // loss or the symmetrised policy.
  const bool mirror_images = mirror || m.symmetric;
  check_batch(batch, m.net->rnn_units(), mirror_images);

  const auto f32 = torch::TensorOptions().dtype(torch::kFloat32);
  auto view = [&](const std::vector<float>& v, std::int64_t cols) {
    return torch::from_blob(const_cast<float*>(v.data()), {n, cols}, f32);
  };
  const torch::Tensor obs = view(batch.obs, kObsDim);
  const torch::Tensor obs_mirror =
      mirror_images ? view(batch.obs_mirror, kObsDim) : torch::Tensor();
  const torch::Tensor action_mirror_sign =
      torch::tensor(std::vector<float>(kActionMirrorSign.begin(), kActionMirrorSign.end()));
  const torch::Tensor action = view(batch.action, kActionDim);
  const torch::Tensor old_log_prob = view(batch.old_log_prob, 1).squeeze(1);
  // rl_games' prepare_dataset: the old values, then the returns, each through the value
  // normaliser in train mode.
  std::vector<float> value_in = batch.old_value, return_in = batch.returns;
  if (m.cfg.normalize_value) {
    value_in =
        update_and_normalize(m.value_stats, batch.old_value, nets::PolicyNetImpl::kValueClip);
    return_in = update_and_normalize(m.value_stats, batch.returns, nets::PolicyNetImpl::kValueClip);
    m.sync_buffers();
  }
  const torch::Tensor old_value = view(value_in, 1).squeeze(1);
  const torch::Tensor returns = view(return_in, 1).squeeze(1);
  torch::Tensor advantage;
  // The policy each pass's KL is measured against: the behaviour policy at first; with
  // kl_reference previous_pass (rl_games' update_mu_sigma) each minibatch's entries are
  // replaced by the policy that the pass evaluated, so later mini-epochs measure the change
  // since the previous pass over those samples.
  torch::Tensor ref_mu = view(batch.old_mu, kActionDim).clone();
  torch::Tensor ref_sigma = torch::exp(view(batch.old_log_std, kActionDim));
  {
    torch::NoGradGuard no_grad;
    advantage = view(batch.advantage, 1).squeeze(1).clone();
    if (m.cfg.normalize_advantage && n > 1) {
      advantage = (advantage - advantage.mean()) / (advantage.std() + 1e-8);
    }
  }
  const bool refresh_reference = m.cfg.kl_reference == "previous_pass";
  const bool shuffled = m.cfg.minibatch_order == "shuffled";

  // Minibatches are drawn from `items`: rows, or (recurrent) whole sequences of T rows.
  const int H = m.net->rnn_units();
  const std::int64_t T = H > 0 ? batch.seq_len : 1;
  const std::int64_t items = n / T;
  torch::Tensor h0_all, h0_mirror_all, reset_all;
  if (H > 0) {
    h0_all = torch::from_blob(const_cast<float*>(batch.rnn_h0.data()), {items, H}, f32);
    if (mirror_images) {
      h0_mirror_all =
          torch::from_blob(const_cast<float*>(batch.rnn_h0_mirror.data()), {items, H}, f32);
    }
    reset_all = torch::from_blob(const_cast<std::uint8_t*>(batch.reset.data()), {n}, torch::kUInt8);
  }
  const std::int64_t mb = std::max<std::int64_t>(1, std::min<std::int64_t>(m.cfg.minibatch, n) / T);
  const std::int64_t num_mb = std::max<std::int64_t>(1, items / mb);
  std::vector<std::int64_t> order(static_cast<std::size_t>(items));
  std::iota(order.begin(), order.end(), 0);
  // Rows of the items [lo, hi) of the pass' order; recurrent: in [t][s] order.
  const auto rows_of = [&](const torch::Tensor& item_ids) {
    if (H == 0) return item_ids;
    return (item_ids.unsqueeze(0) * T + torch::arange(T, torch::kInt64).unsqueeze(1)).reshape(-1);
  };
  // The policy on the rows `idx` of the items `item_ids`: a GRU replays each sequence from its
  // start state. policy.symmetric: the symmetrised policy, the mean of the policy on the rows
  // and, mirrored back, on their mirror images (replayed from their own start states), as the
  // actors act with it.
  const auto policy_on = [&](const torch::Tensor& idx, const torch::Tensor& item_ids) {
    const auto run = [&](const torch::Tensor& o, const torch::Tensor& h0) {
      return H == 0 ? m.net->forward(o.index_select(0, idx))
                    : m.net->sequence(o.index_select(0, idx), h0.index_select(0, item_ids),
                                      reset_all.index_select(0, idx));
    };
    nets::PolicyOutput out = run(obs, h0_all);
    if (m.symmetric) {
      const nets::PolicyOutput mo = run(obs_mirror, h0_mirror_all);
      out.mean = 0.5 * (out.mean + mo.mean * action_mirror_sign);
      out.value = 0.5 * (out.value + mo.value);
    }
    return out;
  };
  {
    // How far the learner's policy already is from the one that acted, before it learns from
    // the batch (and before the first pass updates the state normaliser): the policy lag's
    // share of kl_first_epoch plus any actor/learner mismatch; float rounding in sync mode.
    // The exact KL, without rl_games' guards (which put equal policies at about -3e-4 with
    // sigmas near 0.2), so that 0 means the same policy.
    torch::NoGradGuard no_grad;
    const torch::Tensor all_items = torch::arange(items, torch::kInt64);
    const torch::Tensor idx = rows_of(all_items);
    const nets::PolicyOutput out = policy_on(idx, all_items);
    const torch::Tensor sigma = torch::exp(out.log_std).expand_as(out.mean);
    stats.kl_behaviour = nets::gaussian_kl(out.mean, sigma, ref_mu.index_select(0, idx),
                                           ref_sigma.index_select(0, idx), 0.0)
                             .item<double>();
  }
  m.net->train();
  double kl_sum = 0, a_sum = 0, c_sum = 0, b_sum = 0, e_sum = 0, clip_sum = 0, mirror_sum = 0;
  double grad_sum = 0, grad_rnn_sum = 0;  // over every minibatch of the update
  torch::Tensor abs_mu_sum = torch::zeros({kActionDim}, f32);
  for (int epoch = 0; epoch < m.cfg.mini_epochs; ++epoch) {
    if (shuffled) {
      std::iota(order.begin(), order.end(), 0);
      std::shuffle(order.begin(), order.end(), m.rng);
    }
    const torch::Tensor perm = torch::from_blob(order.data(), {items}, torch::kInt64);
    kl_sum = a_sum = c_sum = b_sum = e_sum = clip_sum = mirror_sum = 0;
    abs_mu_sum.zero_();
    for (std::int64_t k = 0; k < num_mb; ++k) {
      // Near-equal minibatches covering every sample once per epoch (rl_games requires the
      // batch to be a multiple of the minibatch and leaves any rest out).
      const std::int64_t lo = k * items / num_mb, hi = (k + 1) * items / num_mb;
      const torch::Tensor item_ids = perm.slice(0, lo, hi);
      const torch::Tensor idx = rows_of(item_ids);
      if (epoch == 0) {
        // The symmetrised policy sees both images of each row: its normaliser does too.
        m.update_obs_stats(
            m.symmetric ? torch::cat({obs.index_select(0, idx), obs_mirror.index_select(0, idx)})
                        : obs.index_select(0, idx));
      }
      const nets::PolicyOutput out = policy_on(idx, item_ids);
      const torch::Tensor a = action.index_select(0, idx);
      const torch::Tensor log_prob = nets::gaussian_log_prob(out.mean, out.log_std, a);
      const PpoLossTerms loss =
          ppo_loss(log_prob, old_log_prob.index_select(0, idx), advantage.index_select(0, idx),
                   out.value.squeeze(1), old_value.index_select(0, idx),
                   returns.index_select(0, idx), out.mean, out.log_std, m.cfg);
      torch::Tensor total = loss.total;
      if (mirror) {
        // The policy's mean on the mirror images is pulled towards the mirror image of what it
        // does on the batch, as the env flies it (clipped to [-1, 1]; beyond a bound nothing
        // is pulled back). The target is held fixed, as in Mittal et al.'s rsl_rl, so the
        // loss teaches the mirror images what the policy does rather than pulling both
        // towards each other. A GRU replays the mirror images from the state the actor's
        // policy had on them at the chunk start (rnn_h0_mirror), so the loss also sees the
        // decisions the state carries in from before the chunk (a wall met seconds ago).
        // The weight must stay small beside PPO's (README, Training).
        const torch::Tensor obs_m = obs_mirror.index_select(0, idx);
        const torch::Tensor target = (out.mean.detach() * action_mirror_sign).clamp(-1.0, 1.0);
        const torch::Tensor mu_m =
            H == 0 ? m.net->forward(obs_m).mean
                   : m.net
                         ->sequence(obs_m, h0_mirror_all.index_select(0, item_ids),
                                    reset_all.index_select(0, idx))
                         .mean;
        torch::Tensor d = mu_m - target;
        d = torch::where(target >= 1.0, d.clamp_max(0.0),
                         torch::where(target <= -1.0, d.clamp_min(0.0), d));
        const torch::Tensor mirror_loss = d.pow(2).sum(-1).mean();
        total = total + m.cfg.mirror_coef * mirror_loss;
        mirror_sum += mirror_loss.item<double>();
      }
      m.adam.zero_grad();
      total.backward();
      if (H > 0) grad_rnn_sum += m.recurrent_grad_norm();
      // Returns the norm before clipping; ppo.grad_norm 0 only measures it.
      grad_sum += torch::nn::utils::clip_grad_norm_(
          m.net->parameters(),
          m.cfg.grad_norm > 0 ? m.cfg.grad_norm : std::numeric_limits<double>::infinity());
      std::vector<torch::Tensor> recurrent_before;
      if (m.cfg.rnn_lr_scale != 1.0) {
        for (const torch::Tensor& w : m.recurrent_weights()) {
          recurrent_before.push_back(w.detach().clone());
        }
      }
      m.adam.step();
      if (!recurrent_before.empty()) m.scale_recurrent_step(recurrent_before);
      double kl;
      {
        torch::NoGradGuard no_grad;
        // rl_games: policy_kl(mu, sigma, old_mu, old_sigma) of the pass's (pre-step) policy
        // against the stored one, KL(new || old).
        const torch::Tensor mu = out.mean.detach();
        const torch::Tensor sigma = torch::exp(out.log_std.detach()).expand_as(mu);
        abs_mu_sum += mu.abs().mean(0);
        kl = nets::gaussian_kl(mu, sigma, ref_mu.index_select(0, idx),
                               ref_sigma.index_select(0, idx))
                 .item<double>();
        if (refresh_reference) {
          ref_mu.index_copy_(0, idx, mu);
          ref_sigma.index_copy_(0, idx, sigma.contiguous());
        }
      }
      if (m.cfg.lr_schedule == "adaptive") m.set_lr(adaptive_lr(m.lr, kl, m.cfg));
      kl_sum += kl;
      if (epoch == 0) stats.kl_first_epoch += kl / static_cast<double>(num_mb);
      a_sum += loss.actor.item<double>();
      c_sum += loss.critic.item<double>();
      b_sum += loss.bounds.item<double>();
      e_sum += loss.entropy.item<double>();
      clip_sum += loss.clip_fraction.item<double>();
      ++stats.minibatches;
    }
  }
  m.net->eval();
  const double k = static_cast<double>(num_mb);
  stats.kl = kl_sum / k;
  stats.actor_loss = a_sum / k;
  stats.critic_loss = c_sum / k;
  stats.bounds_loss = b_sum / k;
  stats.entropy = e_sum / k;
  stats.clip_fraction = clip_sum / k;
  stats.mirror_loss = mirror_sum / k;
  stats.grad_norm = grad_sum / stats.minibatches;
  stats.grad_norm_recurrent = grad_rnn_sum / stats.minibatches;
  {
    torch::NoGradGuard no_grad;
    const torch::Tensor sigma = torch::exp(m.net->net->log_std.detach());
    for (int d = 0; d < kActionDim; ++d) {
      stats.sigma[d] = sigma[d].item<double>();
      stats.mean_abs_mu[d] = abs_mu_sum[d].item<double>() / k;
    }
  }
  stats.lr = m.lr;
  m.update_average();
  stats.update_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return stats;
}

std::vector<std::uint8_t> PpoTrainer::policy_blob() const {
  return nets::save_module(*impl_->net, architecture());
}

std::vector<std::uint8_t> PpoTrainer::averaged_policy_blob() const {
  // Saving swaps the parameters and puts them back; nothing is modified.
  Impl& m = *impl_;
  return m.average.empty() ? policy_blob() : m.save_with(m.average);
}

std::vector<std::uint8_t> PpoTrainer::checkpoint() const {
  // Saving walks the modules non-const; nothing is modified.
  Impl& m = *impl_;
  std::ostringstream rng;
  rng << m.rng;
  std::ostringstream lr;
  lr << std::hexfloat << m.lr;
  Sections s{{"policy", nets::save_module(*m.net, m.net->architecture())},
             {"adam", nets::save_optimizer(m.adam)},
             {"obs_stats", to_bytes(m.obs_stats.serialize())},
             {"value_stats", to_bytes(m.value_stats.serialize())},
             {"lr", to_bytes(lr.str())},
             {"rng", to_bytes(rng.str())}};
  if (!m.average.empty()) s.emplace("average", m.save_with(m.average));
  return pack_sections(s);
}

void PpoTrainer::restore(const std::vector<std::uint8_t>& bytes) {
  Impl& m = *impl_;
  const std::string what = "PPO checkpoint";
  const Sections s = unpack_sections(bytes, what);
  nets::load_module(*m.net, architecture(), section(s, "policy", what));
  nets::load_optimizer(m.adam, section(s, "adam", what));
  m.obs_stats = nets::RunningStats::deserialize(to_text(section(s, "obs_stats", what)));
  m.value_stats = nets::RunningStats::deserialize(to_text(section(s, "value_stats", what)));
  m.set_lr(std::strtod(to_text(section(s, "lr", what)).c_str(), nullptr));
  std::istringstream rng(to_text(section(s, "rng", what)));
  rng >> m.rng;
  m.sync_buffers();
  m.average.clear();
  if (m.cfg.ema_decay > 0 && s.count("average")) {
    // The average's network, loaded into a copy of this one, keeps only its parameters.
    nets::PolicyNet copy(m.cfg.initial_log_std, m.net->rnn_units());
    nets::load_module(*copy, architecture(), section(s, "average", what));
    for (const torch::Tensor& p : copy->parameters()) m.average.push_back(p.detach().clone());
  }
}

void PpoTrainer::restore_from_mlp(const std::vector<std::uint8_t>& bytes) {
  Impl& m = *impl_;
  if (m.net->rnn_units() == 0) {
    throw std::invalid_argument("restore_from_mlp: this trainer's policy is not recurrent");
  }
  const std::string what = "PPO checkpoint";
  const Sections s = unpack_sections(bytes, what);
  const std::vector<std::uint8_t>& blob = section(s, "policy", what);
  if (nets::blob_architecture(blob) != nets::kPolicyArchitecture) {
    throw std::invalid_argument("restore_from_mlp: the checkpoint's policy is '" +
                                nets::blob_architecture(blob) + "', expected '" +
                                nets::kPolicyArchitecture + "'");
  }
  nets::PolicyNet mlp(0.0, 0);
  nets::load_module(*mlp, nets::kPolicyArchitecture, blob);
  torch::NoGradGuard no_grad;
  nets::ActorCriticImpl& to = *m.net->net;
  const nets::ActorCriticImpl& from = *mlp->net;
  for (std::size_t i = 0; i < 6; i += 2) {
    auto dst = std::dynamic_pointer_cast<torch::nn::LinearImpl>(to.trunk->ptr(i));
    auto src = std::dynamic_pointer_cast<torch::nn::LinearImpl>(from.trunk->ptr(i));
    if (i == 0) {
      dst->weight.zero_();
      dst->weight.narrow(1, 0, kObsDim).copy_(src->weight);
    } else {
      dst->weight.copy_(src->weight);
    }
    dst->bias.copy_(src->bias);
  }
  to.mu_head->weight.copy_(from.mu_head->weight);
  to.mu_head->bias.copy_(from.mu_head->bias);
  to.value_head->weight.copy_(from.value_head->weight);
  to.value_head->bias.copy_(from.value_head->bias);
  to.log_std.copy_(from.log_std);
  // Adam's moments come along for every parameter the MLP had: a fresh Adam's first steps
  // are full-lr steps on a tuned trunk. The first layer's new GRU-state columns get a zero
  // first moment and, as second moment, their row's mean over the observation columns. A
  // zero second moment under the MLP's step count would not be bias-corrected away (Adam
  // divides by 1 - beta2^step, about 1 late in a run), so their first steps would be
  // ~(1 - beta1) / sqrt(1 - beta2) = 3.2 lr where every other weight moves by at most ~lr.
  torch::optim::Adam mlp_adam(mlp->parameters(), torch::optim::AdamOptions(m.lr));
  nets::load_optimizer(mlp_adam, section(s, "adam", what));
  const auto key = [](const torch::Tensor& p) {
    return c10::guts::to_string(p.unsafeGetTensorImpl());
  };
  const auto into = m.net->named_parameters();
  for (const auto& item : mlp->named_parameters()) {
    const auto found = mlp_adam.state().find(key(item.value()));
    const torch::Tensor* dst = into.find(item.key());
    if (found == mlp_adam.state().end() || dst == nullptr) continue;
    const auto& a = static_cast<const torch::optim::AdamParamState&>(*found->second);
    const auto widen = [&](const torch::Tensor& t, bool row_mean) {
      if (t.sizes() == dst->sizes()) return t.clone();
      torch::Tensor w = torch::zeros_like(*dst);
      const std::int64_t old_cols = t.size(1), new_cols = dst->size(1) - old_cols;
      w.narrow(1, 0, old_cols).copy_(t);
      if (row_mean) w.narrow(1, old_cols, new_cols).copy_(t.mean(1, true).expand({-1, new_cols}));
      return w;
    };
    auto state = std::make_unique<torch::optim::AdamParamState>();
    state->step(a.step());
    state->exp_avg(widen(a.exp_avg(), false));
    state->exp_avg_sq(widen(a.exp_avg_sq(), true));
    m.adam.state()[key(*dst)] = std::move(state);
  }
  m.obs_stats = nets::RunningStats::deserialize(to_text(section(s, "obs_stats", what)));
  m.value_stats = nets::RunningStats::deserialize(to_text(section(s, "value_stats", what)));
  m.set_lr(std::strtod(to_text(section(s, "lr", what)).c_str(), nullptr));
  m.sync_buffers();
}

}  // namespace navrl::learner
