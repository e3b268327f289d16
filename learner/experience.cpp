#include "learner/experience.h"

#include <ostream>

#include "messages/episode_outcome.h"
#include "messages/experience_layout.h"
#include "sim/observation_layout.h"

namespace navrl::learner {

std::string ChunkGate::drop(const std::string& reason, std::string detail) {
  ++dropped_[reason];
  detail_ = std::move(detail);
  return reason;
}

std::uint64_t ChunkGate::dropped_total() const {
  std::uint64_t n = 0;
  for (const auto& [reason, count] : dropped_) n += count;
  return n;
}

std::string ChunkGate::admit(const msg::ExperienceChunkV2& c, std::uint64_t policy_version,
                             std::uint64_t encoder_version) {
  const std::string from =
      "chunk " + std::to_string(c.sequence_number()) + " of actor " + std::to_string(c.actor_id());
  if (c.run_id() != run_id_) {
    return drop("wrong_run", from + " is for run '" + c.run_id() + "', expected '" + run_id_ + "'");
  }
  if (const std::string why = messages::check_chunk(c); !why.empty()) {
    return drop("malformed", from + ": " + why);
  }
  // With the mirror loss or the symmetrised policy each step also carries the flipped image's
  // latent.
  const int obs_dim = mirror_layout_ ? kMirrorChunkObsDim : kObsDim;
  if (c.num_steps() != static_cast<std::uint32_t>(ppo_.horizon) ||
      c.obs_dim() != static_cast<std::uint32_t>(obs_dim) ||
      c.act_dim() != static_cast<std::uint32_t>(kActionDim) ||
      c.rnn_units() != static_cast<std::uint32_t>(rnn_units_)) {
    return drop("shape", from + " has T=" + std::to_string(c.num_steps()) +
                             " obs_dim=" + std::to_string(c.obs_dim()) +
                             " act_dim=" + std::to_string(c.act_dim()) +
                             " rnn_units=" + std::to_string(c.rnn_units()) + ", expected T=" +
                             std::to_string(ppo_.horizon) + " obs_dim=" + std::to_string(obs_dim) +
                             (mirror_layout_ ? " (ppo.mirror_coef > 0 or policy.symmetric)" : "") +
                             " act_dim=" + std::to_string(kActionDim) +
                             " rnn_units=" + std::to_string(rnn_units_) + " (policy.recurrent)");
  }
  if (c.policy_version() > policy_version || c.encoder_version() > encoder_version) {
    return drop("future_version",
                from + " claims policy v" + std::to_string(c.policy_version()) + " / encoder v" +
                    std::to_string(c.encoder_version()) + ", newer than the learner's v" +
                    std::to_string(policy_version) + " / v" + std::to_string(encoder_version));
  }
  const bool sync = ppo_.mode == "sync";
  const std::uint64_t max_lag = sync ? 0 : static_cast<std::uint64_t>(ppo_.max_policy_lag);
  if (policy_version - c.policy_version() > max_lag) {
    return drop("stale_policy", from + " is from policy v" + std::to_string(c.policy_version()) +
                                    ", current v" + std::to_string(policy_version) +
                                    " (allowed lag " + std::to_string(max_lag) + ")");
  }
  // Latents of an older encoder are only close to the current ones (the anchor term keeps
  // them so): async accepts one encoder version of lag, sync none.
  const std::uint64_t max_encoder_lag = sync ? 0 : 1;
  if (encoder_version - c.encoder_version() > max_encoder_lag) {
    return drop("stale_encoder", from + " is from encoder v" + std::to_string(c.encoder_version()) +
                                     ", current v" + std::to_string(encoder_version));
  }
  return "";
}

namespace {
bool worth_logging(std::uint64_t count) { return count <= 5 || count % 1000 == 0; }
}  // namespace

bool RecordGate::admit(const msg::EpisodeEnd& e) {
  const std::string why = e.run_id() != run_id_
                              ? "run '" + e.run_id() + "', expected '" + run_id_ + "'"
                              : messages::check_episode_end(e);
  if (why.empty()) return true;
  if (worth_logging(++dropped_episodes_)) {
    log_ << "learner: dropped an episode end of actor " << e.actor_id() << " (" << why << "; "
         << dropped_episodes_ << " dropped so far)\n";
  }
  return false;
}

bool RecordGate::admit(const msg::DepthFrame& f) {
  std::string why = messages::check_depth_frame(f);
  if (f.width() != static_cast<std::uint32_t>(width_) ||
      f.height() != static_cast<std::uint32_t>(height_)) {
    why = std::to_string(f.width()) + "x" + std::to_string(f.height()) + " pixels, expected " +
          std::to_string(width_) + "x" + std::to_string(height_);
  }
  if (f.run_id() != run_id_) why = "run '" + f.run_id() + "', expected '" + run_id_ + "'";
  if (why.empty()) return true;
  if (worth_logging(++dropped_frames_)) {
    log_ << "learner: dropped a depth frame of actor " << f.actor_id() << " (" << why << "; "
         << dropped_frames_ << " dropped so far)\n";
  }
  return false;
}

namespace {

// A chunk's observations [n][obs_dim] onto the batch: o = [s | z] into obs, and for a chunk
// of a run with the mirror loss ([s | z | z_m]) the mirror image [M s | z_m] into obs_mirror.
// `order` lists the chunk rows in batch order.
void append_observations(const std::vector<float>& in, std::size_t obs_dim,
                         const std::vector<std::size_t>& order, PpoBatch& batch) {
  const bool mirror = obs_dim == static_cast<std::size_t>(kMirrorChunkObsDim);
  batch.obs.reserve(batch.obs.size() + order.size() * kObsDim);
  if (mirror) batch.obs_mirror.reserve(batch.obs_mirror.size() + order.size() * kObsDim);
  for (const std::size_t row : order) {
    const float* o = in.data() + row * obs_dim;
    batch.obs.insert(batch.obs.end(), o, o + kObsDim);
    if (!mirror) continue;
    const std::size_t at = batch.obs_mirror.size();
    batch.obs_mirror.resize(at + kObsDim);
    mirror_states(o, 1, batch.obs_mirror.data() + at);
    std::copy_n(o + kObsDim, kLatentDim, batch.obs_mirror.data() + at + kStateDim);
  }
}

// The recurrent layout: env b's T steps become rows [b*T, (b+1)*T) after `at`.
void append_sequences(const msg::ExperienceChunkV2& c, const PpoConfig& ppo, PpoBatch& batch) {
  const std::size_t T = c.num_steps(), B = c.num_envs(), H = c.rnn_units();
  const std::size_t n = T * B, at = batch.size();
  if (at == 0) {
    batch.rnn_units = static_cast<int>(H);
    batch.seq_len = static_cast<int>(T);
  }
  std::vector<float> adv(n), ret(n);  // [T][B]
  compute_gae(static_cast<int>(T), static_cast<int>(B), c.value().data(), c.reward().data(),
              c.terminated().data(), c.truncated().data(), c.last_value().data(), ppo.gamma,
              ppo.lambda, adv.data(), ret.data());
  const auto rows = [&](std::vector<float>& out, const std::vector<float>& in, std::size_t dim) {
    out.reserve(out.size() + n * dim);
    for (std::size_t b = 0; b < B; ++b) {
      for (std::size_t t = 0; t < T; ++t) {
        const auto from = in.begin() + static_cast<long>((t * B + b) * dim);
        out.insert(out.end(), from, from + static_cast<long>(dim));
      }
    }
  };
  std::vector<std::size_t> order;  // env-major
  order.reserve(n);
  for (std::size_t b = 0; b < B; ++b) {
    for (std::size_t t = 0; t < T; ++t) order.push_back(t * B + b);
  }
  append_observations(c.obs(), c.obs_dim(), order, batch);
  rows(batch.action, c.action(), kActionDim);
  rows(batch.old_mu, c.action_mean(), kActionDim);
  rows(batch.old_log_prob, c.log_prob(), 1);
  rows(batch.old_value, c.value(), 1);
  rows(batch.advantage, adv, 1);
  rows(batch.returns, ret, 1);
  for (std::size_t i = 0; i < n; ++i) {
    batch.old_log_std.insert(batch.old_log_std.end(), c.action_log_std().begin(),
                             c.action_log_std().end());
  }
  // rnn_state is h [B][H], and in the mirror layout h_m [B][H] after it.
  const auto h_end = c.rnn_state().begin() + static_cast<long>(B * H);
  batch.rnn_h0.insert(batch.rnn_h0.end(), c.rnn_state().begin(), h_end);
  if (c.obs_dim() == static_cast<std::uint32_t>(kMirrorChunkObsDim)) {
    batch.rnn_h0_mirror.insert(batch.rnn_h0_mirror.end(), h_end, c.rnn_state().end());
  }
  for (std::size_t b = 0; b < B; ++b) {
    // The actor zeroes the state after a step that ended an episode; the chunk's start state
    // already is the one step 0 used.
    batch.reset.push_back(0);
    for (std::size_t t = 1; t < T; ++t) {
      const std::size_t prev = (t - 1) * B + b;
      batch.reset.push_back(c.terminated()[prev] || c.truncated()[prev] ? 1 : 0);
    }
  }
}

}  // namespace

void append_chunk(const msg::ExperienceChunkV2& c, const PpoConfig& ppo, PpoBatch& batch) {
  if (c.rnn_units() > 0) return append_sequences(c, ppo, batch);
  const int T = static_cast<int>(c.num_steps()), B = static_cast<int>(c.num_envs());
  const std::size_t n = static_cast<std::size_t>(T) * B;
  const std::size_t at = batch.size();
  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = i;
  append_observations(c.obs(), c.obs_dim(), order, batch);
  batch.action.insert(batch.action.end(), c.action().begin(), c.action().end());
  batch.old_mu.insert(batch.old_mu.end(), c.action_mean().begin(), c.action_mean().end());
  for (std::size_t i = 0; i < n; ++i) {
    batch.old_log_std.insert(batch.old_log_std.end(), c.action_log_std().begin(),
                             c.action_log_std().end());
  }
  batch.old_log_prob.insert(batch.old_log_prob.end(), c.log_prob().begin(), c.log_prob().end());
  batch.old_value.insert(batch.old_value.end(), c.value().begin(), c.value().end());
  batch.advantage.resize(at + n);
  batch.returns.resize(at + n);
  compute_gae(T, B, c.value().data(), c.reward().data(), c.terminated().data(),
              c.truncated().data(), c.last_value().data(), ppo.gamma, ppo.lambda,
              batch.advantage.data() + at, batch.returns.data() + at);
}

}  // namespace navrl::learner
