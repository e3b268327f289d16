#include "actors/actor.h"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <utility>

#include "actors/actor_endpoints.h"
#include "actors/actor_timing.h"
#include "actors/env_pool.h"
#include "actors/learner_follower.h"
#include "cli/app.h"
#include "messages/episode_outcome.h"
#include "messages/experience_layout.h"
#include "messages/weights_codec.h"
#include "nets/encoder_inference.h"
#include "nets/net_blob.h"
#include "nets/policy_inference.h"
#include "sim/layout.h"
#include "sim/observation_layout.h"
#include "util/clock.h"
#include "util/cpu_affinity.h"
#include "util/json.h"
#include "util/stop.h"

namespace navrl::actors {
namespace {

using Clock = std::chrono::steady_clock;

// The DDS Security identity of actor `id` (dds/security.h): actor_<id>, else the shared one.
std::string security_role(int id) { return "actor_" + std::to_string(id); }

// Adds the wall time of its scope to `total` [ns]: two clock reads, so it times a batch
// step's stages, not single envs.
class ScopedNs {
 public:
  explicit ScopedNs(std::uint64_t& total) : total_(total), t0_(steady_ns()) {}
  ~ScopedNs() { total_ += steady_ns() - t0_; }
  ScopedNs(const ScopedNs&) = delete;
  ScopedNs& operator=(const ScopedNs&) = delete;

 private:
  std::uint64_t& total_;
  std::uint64_t t0_;
};

class Actor {
 public:
  Actor(const Config& cfg, const ActorOptions& o)
      : cfg_(cfg),
        opt_(o),
        participant_(std::make_unique<dds::Participant>(cfg.run, cfg.dds, security_role(o.id))),
        io_(std::make_unique<ActorEndpoints>(*participant_)),
        pool_(make_env_params(cfg.sim), cfg.actor.num_envs,
              static_cast<std::uint64_t>(cfg.run.seed), o.id),
        policy_slot_({cfg.run.run_id, msg::POLICY,
                      nets::policy_architecture(cfg.policy.hidden_units()),
                      static_cast<std::uint64_t>(cfg.dds.weights_max_bytes)}),
        encoder_slot_({cfg.run.run_id, msg::ENCODER,
                       nets::encoder_architecture(cfg.sim.camera_height, cfg.sim.camera_width),
                       static_cast<std::uint64_t>(cfg.dds.weights_max_bytes)}),
        follower_(cfg.actor.reconnect_after_s),
        rng_(mix_seed(static_cast<std::uint64_t>(cfg.run.seed), o.id, 0xAC7105ULL)),
        level_(cfg.sim.level),
        encoder_precision_(nets::encoder_precision(cfg.actor.encoder_precision)) {
    B_ = pool_.num_envs();
    obs_.assign(static_cast<std::size_t>(B_) * kObsDim, 0.f);
    mean_.resize(static_cast<std::size_t>(B_) * kActionDim);
    value_.resize(static_cast<std::size_t>(B_));
    actions_.resize(static_cast<std::size_t>(B_) * kActionDim);
    H_ = cfg.policy.hidden_units();
    hidden_.assign(static_cast<std::size_t>(B_) * static_cast<std::size_t>(H_), 0.f);
    mirror_ = cfg.ppo.mirror_coef > 0 || cfg.policy.symmetric;
    symmetric_ = cfg.policy.symmetric;
    mirror_stream_ = symmetric_ || (mirror_ && H_ > 0);
    if (mirror_stream_) {
      mirror_obs_.assign(obs_.size(), 0.f);
      scratch_state_.assign(static_cast<std::size_t>(B_) * kStateDim, 0.f);
      mirror_hidden_ = hidden_;
      mirror_mean_ = mean_;
      mirror_value_ = value_;
    }
    messages::resize_chunk(
        chunk_, messages::ChunkShape{static_cast<std::uint32_t>(cfg.ppo.horizon),
                                     static_cast<std::uint32_t>(B_),
                                     static_cast<std::uint32_t>(chunk_obs_dim()), kActionDim,
                                     static_cast<std::uint32_t>(H_)});
    chunk_.run_id(cfg.run.run_id);
    chunk_.actor_id(o.id);
    char host[256] = {};
    gethostname(host, sizeof host - 1);
    hostname_ = host;
  }

  int run() {
    std::cerr << "actor " << opt_.id << ": " << B_ << " envs " << pool_.image_width() << "x"
              << pool_.image_height() << ", " << nets::to_string(encoder_precision_) << " encoder, "
              << participant_->description() << ", run '" << cfg_.run.run_id << "'\n";
    pool_.set_level(level_);
    pool_.reset_all();
    const auto start = Clock::now();
    auto last_wait_log = start;
    while (!stop_requested() && command_ != msg::STOP) {
      if (opt_.max_seconds > 0 &&
          std::chrono::duration<double>(Clock::now() - start).count() > opt_.max_seconds) {
        break;
      }
      {
        ScopedNs t(stage_ns_.dds);
        poll_inputs();
      }
      const bool ready = encoder_ && policy_;
      // Sync: after its share of chunks, wait for the next policy and the control that goes
      // with it (the level it must run at).
      const bool wait_sync = sync_chunks_ > 0 && (sent_this_version_ >= sync_chunks_ ||
                                                  control_policy_version_ < policy_version_);
      if (!ready || command_ == msg::PAUSE || wait_sync || command_ != msg::RUN) {
        ScopedNs waiting(stage_ns_.wait);
        heartbeat(ready ? msg::PAUSED : msg::STARTING);
        if (!ready &&
            Clock::now() - last_wait_log > std::chrono::duration<double>(cfg_.actor.wait_log_s)) {
          std::cerr << "actor " << opt_.id << ": waiting for "
                    << (!policy_ ? "policy weights" : "encoder weights")
                    << (!have_control_ ? " and control" : "") << " from the learner\n";
          last_wait_log = Clock::now();
        }
        // Waiting for a learner this actor has worked with, and nothing comes.
        if (announced_ && command_ == msg::RUN && unreachable_for(last_heard_)) {
          reconnect("no weights or control from the learner while waiting");
        }
        io_->weights.wait_for_data(std::chrono::milliseconds(20));
        continue;
      }
      if (!announced_) {
        // A chunk written before a reader matched is lost to it (VOLATILE): a recorder that
        // must reproduce the run has to see the first one too.
        if (cfg_.actor.wait_readers > 1 &&
            !io_->experience.wait_for_readers(cfg_.actor.wait_readers, std::chrono::seconds(10))) {
          std::cerr << "actor " << opt_.id << ": fewer than " << cfg_.actor.wait_readers
                    << " experience readers after 10 s (actor.wait_readers); going on\n";
        }
        std::cerr << "actor " << opt_.id << ": running with policy v" << policy_version_
                  << " encoder v" << encoder_version_ << " at level " << level_ << "\n";
        announced_ = true;
        start_timing();
      }
      collect_chunk();
      {
        ScopedNs t(stage_ns_.dds);
        heartbeat(msg::RUNNING);
      }
      progress_line();
      // Also while running: an actor killed in the middle of a long chunk (thesis images
      // under load) still leaves its stage times up to the last write.
      if (!opt_.timing_json.empty() && Clock::now() - last_timing_write_ > kTimingWritePeriod) {
        write_timing(steady_ns());
        last_timing_write_ = Clock::now();
      }
    }
    const std::uint64_t loop_end_ns = steady_ns();
    // The last line of the log says why (navrl train quotes it when all its actors stop).
    std::string why = "--max-seconds";
    if (command_ == msg::STOP) {
      why = "STOP from learner " + messages::describe(follower_.followed());
    } else if (stop_requested()) {
      why = "signal";
    }
    command_ = msg::STOP;
    heartbeat(msg::STOPPING, true);
    io_->experience.wait_for_acknowledgments(std::chrono::seconds(2));
    std::cerr << "actor " << opt_.id << ": stopped (" << why << ") after " << env_steps_
              << " env steps, " << chunks_sent_ << " chunks, " << episodes_ << " episodes";
    if (refused_control_ + refused_weights_ > 0) {
      std::cerr << "; refused " << refused_control_ << " control and " << refused_weights_
                << " weights samples (another learner's, or numbered too far ahead)";
    }
    std::cerr << "\n";
    if (!opt_.timing_json.empty()) write_timing(loop_end_ns);
    return 0;
  }

 private:
  void poll_inputs() {
    offer_refused_again(Clock::now());
    msg::Control c;
    while (io_->control.take(c)) on_control(std::move(c));
    msg::Weights w;
    while (io_->weights.take(w)) on_weights(std::move(w));
  }

  // A learner refused after the followed one went quiet may be its successor (a restarted
  // learner, whose TRANSIENT_LOCAL samples came once): when the followed one has been silent
  // too long, the newest of those samples are offered again, and the first accepted starts
  // following it. A sample refused while the followed learner still talked is dropped.
  void offer_refused_again(Clock::time_point now) {
    if (!follower_.silent(now)) return;
    const Clock::time_point quiet_since = follower_.last_accepted();
    if (auto r = std::exchange(pending_control_, std::nullopt); r && r->at > quiet_since) {
      on_control(std::move(r->sample));
    }
    for (auto& slot : pending_weights_) {
      if (auto r = std::exchange(slot, std::nullopt); r && r->at > quiet_since) {
        on_weights(std::move(r->sample));
      }
    }
  }

  void on_control(msg::Control&& c) {
    if (c.run_id() != cfg_.run.run_id) return;
    const auto now = Clock::now();
    const messages::LearnerIdentity from = messages::learner_of(c);
    const Verdict verdict =
        follower_.check(LearnerFollower::kControl, from, c.sequence_number(), control_seq_, now);
    if (!admitted(verdict, from, "control", c.sequence_number(), control_seq_, refused_control_)) {
      if (verdict == Verdict::kOtherLearner) {
        pending_control_ = Refused<msg::Control>{std::move(c), now};
      }
      return;
    }
    last_heard_ = now;
    if (verdict == Verdict::kNext && c.sequence_number() <= control_seq_) return;
    if (c.target_actor() >= 0 && static_cast<std::uint32_t>(c.target_actor()) != opt_.id) return;
    if (c.curriculum_level() >= static_cast<std::uint32_t>(sim::kNumLevels) ||
        !(c.review_fraction() >= 0.f && c.review_fraction() <= 1.f)) {
      ++controls_rejected_;
      std::cerr << "actor " << opt_.id << ": ignored a control with level " << c.curriculum_level()
                << " and review fraction " << c.review_fraction() << " (expected a level 0-"
                << sim::kNumLevels - 1 << " and a fraction in [0, 1])\n";
      return;
    }
    follow(LearnerFollower::kControl, from, now);
    control_seq_ = c.sequence_number();
    have_control_ = true;
    command_ = c.command();
    sync_chunks_ = c.sync_chunks();
    control_policy_version_ = c.policy_version();
    if (static_cast<int>(c.curriculum_level()) != level_) {
      level_ = static_cast<int>(c.curriculum_level());
      pool_.set_level(level_);  // new episodes start at the new level
      std::cerr << "actor " << opt_.id << ": curriculum level " << level_ << "\n";
    }
    if (c.review_fraction() != review_fraction_) {
      review_fraction_ = c.review_fraction();
      pool_.set_review_fraction(review_fraction_);
    }
  }

  void on_weights(msg::Weights&& w) {
    const auto now = Clock::now();
    const bool policy = w.kind() == msg::POLICY;
    messages::WeightsSlot& slot = policy ? policy_slot_ : encoder_slot_;
    const messages::LearnerIdentity from = messages::learner_of(w);
    const LearnerFollower::Stream stream =
        policy ? LearnerFollower::kPolicy : LearnerFollower::kEncoder;
    const std::uint64_t version = w.version();
    const Verdict verdict = follower_.check(stream, from, version, slot.version(), now);
    if (!admitted(verdict, from, policy ? "policy weights" : "encoder weights", version,
                  slot.version(), refused_weights_)) {
      if (verdict == Verdict::kOtherLearner) {
        pending_weights_[policy ? 0 : 1] = Refused<msg::Weights>{std::move(w), now};
      }
      return;
    }
    last_heard_ = now;
    const bool fresh = verdict == Verdict::kFresh;
    const auto offer = slot.offer(std::move(w), fresh);
    if (offer == messages::WeightsSlot::Offer::kRejected) {
      ++weights_rejected_;
      std::cerr << "actor " << opt_.id << ": rejected weights: " << slot.last_error() << "\n";
      return;
    }
    if (policy) newest_policy_seen_ = fresh ? version : std::max(newest_policy_seen_, version);
    if (offer != messages::WeightsSlot::Offer::kAccepted) return;
    follow(stream, from, now);
    try {
      if (policy) {
        policy_ = std::make_unique<nets::PolicyInference>(slot.current().blob());
        policy_version_ = slot.version();
        sent_this_version_ = 0;
      } else {
        encoder_ = nets::make_fast_encoder(slot.current().blob(), pool_.image_height(),
                                           pool_.image_width(), encoder_precision_);
        encoder_version_ = slot.version();
        obs_encoder_version_ = 0;  // re-encode the current observation
      }
    } catch (const nets::BlobError& e) {
      ++weights_rejected_;
      std::cerr << "actor " << opt_.id << ": cannot load " << (policy ? "policy" : "encoder")
                << " v" << slot.version() << ": " << e.what() << "\n";
    }
  }

  using Verdict = LearnerFollower::Verdict;

  // True for a sample the follower lets through; another learner's, or one numbered too far
  // ahead, is counted in `refused` and logged (at once for a new cause, a kind of sample and
  // its learner, then every actor.wait_log_s: one sample per iteration would flood the log).
  bool admitted(Verdict verdict, const messages::LearnerIdentity& from, const char* what,
                std::uint64_t number, std::uint64_t last, std::uint64_t& refused) {
    if (verdict == Verdict::kNext || verdict == Verdict::kFresh) return true;
    ++refused;
    const bool other = verdict == Verdict::kOtherLearner;
    const std::string cause =
        std::string(other ? "other " : "ahead ") + what + " " + messages::describe(from);
    const auto now = Clock::now();
    const auto logged = refusal_logged_.find(cause);
    if (logged != refusal_logged_.end() &&
        now - logged->second < std::chrono::duration<double>(cfg_.actor.wait_log_s)) {
      return false;
    }
    if (refusal_logged_.size() >= 64) refusal_logged_.clear();  // a flood of identities
    refusal_logged_[cause] = now;
    std::cerr << "actor " << opt_.id << ": ";
    if (other) {
      std::cerr << "second learner " << messages::describe(from) << " on run '" << cfg_.run.run_id
                << "': ignored its " << what << "; following "
                << messages::describe(follower_.followed()) << " (heard " << std::fixed
                << std::setprecision(1) << follower_.silent_s(now)
                << " s ago; another learner is followed once it is silent for "
                << follower_.silence_limit_s() << " s)";
    } else {
      std::cerr << "refused " << what << " " << number << " of learner " << messages::describe(from)
                << ": more than " << kMaxLead << " ahead of the last accepted " << last
                << " (forged or corrupt; a stream silent for " << follower_.silence_limit_s()
                << " s starts afresh)";
    }
    std::cerr << "; refused so far: " << refused_control_ << " control, " << refused_weights_
              << " weights samples\n";
    return false;
  }

  // Records a sample of `from` the actor applied, saying so when it follows a new learner.
  void follow(LearnerFollower::Stream stream, const messages::LearnerIdentity& from,
              Clock::time_point now) {
    if (!follower_.following()) {
      std::cerr << "actor " << opt_.id << ": following learner " << messages::describe(from)
                << "\n";
    } else if (follower_.followed() != from) {
      std::cerr << "actor " << opt_.id << ": following learner " << messages::describe(from)
                << " (learner " << messages::describe(follower_.followed()) << " silent for "
                << std::fixed << std::setprecision(1) << follower_.silent_s(now) << " s)\n";
    }
    follower_.accepted(stream, from, now);
  }

  // policy.symmetric: the means and values of the policy become those of the symmetrised one,
  // (mu(o) + S mu(M o)) / 2 and (V(o) + V(M o)) / 2, from the mirror stream's.
  void symmetrise(std::vector<float>& mean, std::vector<float>& value) const {
    symmetrise_actions(mean.data(), mirror_mean_.data(), B_);
    for (std::size_t b = 0; b < value.size(); ++b) value[b] = 0.5f * (value[b] + mirror_value_[b]);
  }

  // obs_ = [state | mu(depth)] for the pool's current observation; with the mirror loss
  // (ppo.mirror_coef) also mirror_latent_ = mu(depth flipped left-right).
  void observe() {
    ScopedNs t(stage_ns_.encoder);
    latent_.resize(static_cast<std::size_t>(B_) * kLatentDim);
    encoder_->mu(pool_.depth(), B_, latent_.data());
    assemble_observations(pool_.state_obs(), latent_.data(), B_, obs_.data());
    if (mirror_) {
      flipped_.resize(static_cast<std::size_t>(B_) * pool_.image_height() * pool_.image_width());
      flip_columns(pool_.depth(), B_, pool_.image_height(), pool_.image_width(), flipped_.data());
      mirror_latent_.resize(latent_.size());
      encoder_->mu(flipped_.data(), B_, mirror_latent_.data());
      if (mirror_stream_) {
        mirror_states(pool_.state_obs(), B_, scratch_state_.data());
        assemble_observations(scratch_state_.data(), mirror_latent_.data(), B_, mirror_obs_.data());
      }
    }
    obs_encoder_version_ = encoder_version_;
  }

  // The chunk's observation row of each env: o = [s | z], or [s | z | z_m] with the mirror loss.
  int chunk_obs_dim() const { return mirror_ ? kMirrorChunkObsDim : kObsDim; }
  void write_chunk_obs(float* out) const {
    const std::size_t d = static_cast<std::size_t>(chunk_obs_dim());
    for (std::size_t b = 0; b < static_cast<std::size_t>(B_); ++b) {
      std::copy_n(obs_.begin() + static_cast<long>(b * kObsDim), kObsDim, out + b * d);
      if (mirror_) {
        std::copy_n(mirror_latent_.begin() + static_cast<long>(b * kLatentDim), kLatentDim,
                    out + b * d + kObsDim);
      }
    }
  }

  void collect_chunk() {
    const int T = cfg_.ppo.horizon;
    const std::size_t B = static_cast<std::size_t>(B_);
    const std::uint64_t frames_before = depth_frames_written_;
    if (obs_encoder_version_ != encoder_version_) observe();
    const auto& log_std = policy_->log_std();
    float sigma[kActionDim], log_norm = 0;
    for (int k = 0; k < kActionDim; ++k) {
      sigma[k] = std::exp(log_std[static_cast<std::size_t>(k)]);
      log_norm +=
          -log_std[static_cast<std::size_t>(k)] - 0.5f * std::log(2.0f * static_cast<float>(M_PI));
    }
    std::normal_distribution<float> normal(0.f, 1.f);
    // A recurrent policy's state at the chunk start: the learner replays the chunk from it.
    // With the mirror loss also the state of the policy run on the mirror images, after h.
    std::copy(hidden_.begin(), hidden_.end(), chunk_.rnn_state().begin());
    std::copy(mirror_hidden_.begin(), mirror_hidden_.end(),
              chunk_.rnn_state().begin() + static_cast<long>(hidden_.size()));
    float* hidden = H_ > 0 ? hidden_.data() : nullptr;
    for (int t = 0; t < T; ++t) {
      const std::size_t row = static_cast<std::size_t>(t) * B;
      write_chunk_obs(chunk_.obs().data() + row * static_cast<std::size_t>(chunk_obs_dim()));
      {
        ScopedNs p(stage_ns_.policy);
        policy_->act(obs_.data(), B_, mean_.data(), value_.data(), hidden);
        // The mirror stream: the symmetrised policy acts with the mean of both; with the
        // mirror loss it only advances its state, from which the learner replays the chunk's
        // mirror images (a zero state instead would see no decision made before the chunk).
        if (mirror_stream_) {
          policy_->act(mirror_obs_.data(), B_, mirror_mean_.data(), mirror_value_.data(),
                       H_ > 0 ? mirror_hidden_.data() : nullptr);
          if (symmetric_) symmetrise(mean_, value_);
        }
      }
      for (std::size_t b = 0; b < B; ++b) {
        float lp = log_norm;
        for (int k = 0; k < kActionDim; ++k) {
          const std::size_t i = b * kActionDim + static_cast<std::size_t>(k);
          const float eps = cfg_.actor.stochastic ? normal(rng_) : 0.f;
          actions_[i] = mean_[i] + sigma[k] * eps;
          lp += -0.5f * eps * eps;
        }
        chunk_.log_prob()[row + b] = lp;
        chunk_.value()[row + b] = value_[b];
      }
      std::copy(actions_.begin(), actions_.end(),
                chunk_.action().begin() + static_cast<long>(row * kActionDim));
      std::copy(mean_.begin(), mean_.end(),
                chunk_.action_mean().begin() + static_cast<long>(row * kActionDim));
      {
        ScopedNs e(stage_ns_.env);
        pool_.step(actions_.data());
      }
      std::copy_n(pool_.reward(), B, chunk_.reward().begin() + static_cast<long>(row));
      std::copy_n(pool_.terminated(), B, chunk_.terminated().begin() + static_cast<long>(row));
      std::copy_n(pool_.truncated(), B, chunk_.truncated().begin() + static_cast<long>(row));
      reset_ended_states();
      env_steps_ += B;
      {
        ScopedNs d(stage_ns_.dds);
        send_episode_ends();
        send_depth_frames();
        // Also inside a chunk (due every actor.heartbeat_ms): a long chunk (480x270 images,
        // many envs, a loaded core) must not outlast learner.actor_timeout_s in silence.
        heartbeat(msg::RUNNING);
      }
      observe();
    }
    write_chunk_obs(chunk_.last_obs().data());
    {
      // V(o_T) for GAE; the state stays at h_{T-1}: step 0 of the next chunk acts on o_T.
      ScopedNs p(stage_ns_.policy);
      scratch_hidden_ = hidden_;
      policy_->act(obs_.data(), B_, mean_.data(), value_.data(),
                   H_ > 0 ? scratch_hidden_.data() : nullptr);
      if (symmetric_) {
        scratch_hidden_ = mirror_hidden_;
        policy_->act(mirror_obs_.data(), B_, mirror_mean_.data(), mirror_value_.data(),
                     H_ > 0 ? scratch_hidden_.data() : nullptr);
        symmetrise(mean_, value_);
      }
    }
    std::copy(value_.begin(), value_.end(), chunk_.last_value().begin());
    std::copy(log_std.begin(), log_std.end(), chunk_.action_log_std().begin());
    chunk_.sequence_number(chunk_seq_++);
    chunk_.policy_version(policy_version_);
    chunk_.encoder_version(encoder_version_);
    chunk_.curriculum_level(static_cast<std::uint32_t>(level_));
    chunk_.stamp_ns(steady_ns());
    chunk_.depth_frames(static_cast<std::uint32_t>(depth_frames_written_ - frames_before));
    ScopedNs d(stage_ns_.dds);
    messages::seal_chunk(chunk_);
    if (io_->experience.write(chunk_)) {
      ++chunks_sent_;
      ++sent_this_version_;
      last_write_ok_ = Clock::now();
    } else {
      std::cerr << "actor " << opt_.id << ": experience write failed ("
                << io_->experience.last_error() << "); chunk " << chunk_.sequence_number()
                << " lost\n";
      if (unreachable_for(last_write_ok_)) reconnect("experience writes failing");
    }
  }

  // A new episode starts from a zero recurrent state (rl_games zeroes it on done).
  void reset_ended_states() {
    if (H_ == 0) return;
    const std::size_t H = static_cast<std::size_t>(H_);
    for (std::size_t b = 0; b < static_cast<std::size_t>(B_); ++b) {
      if (pool_.terminated()[b] || pool_.truncated()[b]) {
        std::fill_n(hidden_.begin() + static_cast<long>(b * H), H, 0.f);
        if (!mirror_hidden_.empty()) {
          std::fill_n(mirror_hidden_.begin() + static_cast<long>(b * H), H, 0.f);
        }
      }
    }
  }

  // True once `since` is longer ago than actor.reconnect_after_s (0: never).
  bool unreachable_for(Clock::time_point since) const {
    return cfg_.actor.reconnect_after_s > 0 &&
           Clock::now() - since > std::chrono::duration<double>(cfg_.actor.reconnect_after_s);
  }

  // A learner that stays matched but unreachable (the writes fail on a full history), or
  // that never sends again while this actor waits for it: after a network outage longer
  // than the DDS lease, Fast DDS 2.9's discovery-server clients were seen never to find
  // each other again. A new participant registers afresh; the weights slots keep their
  // versions, so only newer weights and control are applied.
  void reconnect(const std::string& why) {
    ++reconnects_;
    std::cerr << "actor " << opt_.id << ": " << why << " for over " << cfg_.actor.reconnect_after_s
              << " s; recreating the DDS participant (reconnect " << reconnects_ << ")\n";
    io_.reset();
    participant_.reset();
    participant_ = std::make_unique<dds::Participant>(cfg_.run, cfg_.dds, security_role(opt_.id));
    io_ = std::make_unique<ActorEndpoints>(*participant_);
    last_write_ok_ = last_heard_ = Clock::now();
  }

  void send_episode_ends() {
    for (const FinishedEpisode& f : pool_.finished()) {
      msg::EpisodeEnd e;
      e.run_id(cfg_.run.run_id);
      e.actor_id(opt_.id);
      e.env_id(f.env_id);
      e.episode_index(episodes_++);
      e.policy_version(policy_version_);
      e.encoder_version(encoder_version_);
      e.curriculum_level(static_cast<std::uint32_t>(f.level));
      e.stamp_ns(steady_ns());
      e.outcome(messages::to_message(f.outcome));
      e.length_steps(static_cast<std::uint32_t>(f.length_steps));
      e.episode_return(static_cast<float>(f.episode_return));
      e.final_goal_distance_m(static_cast<float>(f.final_goal_distance_m));
      e.goal_reached(sim::goal_reached(f.outcome, f.final_goal_distance_m));
      e.goal_W({static_cast<float>(f.p_WG.x()), static_cast<float>(f.p_WG.y()),
                static_cast<float>(f.p_WG.z())});
      e.trajectory_W().reserve(f.trajectory_W.size() * 3);
      for (const Eigen::Vector3f& p : f.trajectory_W) {
        e.trajectory_W().insert(e.trajectory_W().end(), {p.x(), p.y(), p.z()});
      }
      io_->episode_end.write(e);
    }
  }

  void send_depth_frames() {
    if (cfg_.actor.depth_every <= 0) return;
    depth_budget_ += B_;
    const std::uint32_t w = static_cast<std::uint32_t>(pool_.image_width());
    const std::uint32_t h = static_cast<std::uint32_t>(pool_.image_height());
    const std::size_t px = static_cast<std::size_t>(w) * h;
    const double max_mm = cfg_.sim.camera_max_range_m * 1000.0;
    while (depth_budget_ >= cfg_.actor.depth_every) {
      depth_budget_ -= cfg_.actor.depth_every;
      const std::uint32_t env =
          static_cast<std::uint32_t>(depth_env_++ % static_cast<std::uint64_t>(B_));
      messages::resize_depth_frame(frame_, w, h);
      frame_.run_id(cfg_.run.run_id);
      frame_.actor_id(opt_.id);
      frame_.env_id(env);
      frame_.sequence_number(depth_seq_++);
      frame_.policy_version(policy_version_);
      frame_.encoder_version(encoder_version_);
      frame_.curriculum_level(static_cast<std::uint32_t>(level_));
      frame_.stamp_ns(steady_ns());
      frame_.max_range_mm(static_cast<std::uint16_t>(max_mm));
      // The VAE's reservoir gets the rendered image; a denoising VAE adds the noise itself.
      const float* d = pool_.clean_depth() + env * px;
      for (std::size_t i = 0; i < px; ++i) {
        frame_.depth_mm()[i] =
            static_cast<std::uint16_t>(std::lround(std::clamp(d[i], 0.f, 1.f) * max_mm));
      }
      messages::seal_depth_frame(frame_);
      if (io_->depth.write(frame_)) ++depth_frames_written_;
    }
  }

  void heartbeat(msg::ActorState state, bool force = false) {
    const auto now = Clock::now();
    const double dt = std::chrono::duration<double>(now - last_beat_).count();
    if (!force && dt * 1000.0 < cfg_.actor.heartbeat_ms) return;
    msg::ActorStatus s;
    s.run_id(cfg_.run.run_id);
    s.actor_id(opt_.id);
    s.hostname(hostname_);
    s.pid(static_cast<std::uint32_t>(getpid()));
    s.sequence_number(beat_seq_++);
    s.stamp_ns(steady_ns());
    s.state(state);
    s.num_envs(static_cast<std::uint32_t>(B_));
    s.env_steps_per_s(static_cast<float>(dt > 0 ? (env_steps_ - beat_steps_) / dt : 0.0));
    s.env_steps_total(env_steps_);
    s.episodes_total(episodes_);
    s.chunks_sent(chunks_sent_);
    s.write_failures(io_->experience.write_failures() + io_->depth.write_failures() +
                     io_->episode_end.write_failures());
    s.weights_rejected(weights_rejected_);
    s.policy_version(policy_version_);
    s.encoder_version(encoder_version_);
    s.policy_lag(newest_policy_seen_ > policy_version_ ? newest_policy_seen_ - policy_version_ : 0);
    s.curriculum_level(static_cast<std::uint32_t>(level_));
    s.refused_control(refused_control_);
    s.refused_weights(refused_weights_);
    io_->status.write(s);
    last_steps_per_s_ = s.env_steps_per_s();
    last_beat_ = now;
    beat_steps_ = env_steps_;
  }

  // The loop's stage times count from the first chunk on (actors/actor_timing.h).
  void start_timing() {
    stage_ns_ = {};
    timing_start_ns_ = steady_ns();
    render0_ns_ = pool_.render_ns();
    physics0_ns_ = pool_.physics_ns();
    timing_steps0_ = env_steps_;
    timing_chunks0_ = chunks_sent_;
  }

  // --timing-json: the stages of the loop ending at loop_end_ns; "other" is what the
  // measured stages leave of the loop's wall time, so they add up to loop_s.
  void write_timing(std::uint64_t loop_end_ns) const {
    const bool ran = timing_start_ns_ > 0;
    const auto s = [](std::uint64_t ns) { return static_cast<double>(ns) * 1e-9; };
    const std::uint64_t loop = ran ? loop_end_ns - timing_start_ns_ : 0;
    const std::uint64_t render = ran ? pool_.render_ns() - render0_ns_ : 0;
    const std::uint64_t physics = ran ? pool_.physics_ns() - physics0_ns_ : 0;
    const std::uint64_t env_other = stage_ns_.env - std::min(stage_ns_.env, render + physics);
    const std::uint64_t measured =
        stage_ns_.env + stage_ns_.encoder + stage_ns_.policy + stage_ns_.dds + stage_ns_.wait;
    const std::map<std::string, std::uint64_t> by_key = {
        {"render", render},           {"physics", physics},
        {"env_other", env_other},     {"encoder", stage_ns_.encoder},
        {"policy", stage_ns_.policy}, {"dds", stage_ns_.dds},
        {"wait", stage_ns_.wait},     {"other", loop - std::min(loop, measured)}};
    JsonObject js;
    js.add("actor_id", static_cast<double>(opt_.id));
    js.add("num_envs", B_);
    js.add("env_steps", static_cast<double>(env_steps_ - timing_steps0_));
    js.add("chunks", static_cast<double>(chunks_sent_ - timing_chunks0_));
    js.add("loop_s", s(loop));
    for (const TimingStage& stage : kTimingStages) {
      js.add(std::string(stage.key) + "_s", s(by_key.at(stage.key)));
    }
    try {
      js.write(opt_.timing_json);
    } catch (const std::exception& e) {
      std::cerr << "actor " << opt_.id << ": " << e.what() << "\n";
    }
  }

  void progress_line() {
    const auto now = Clock::now();
    if (now - last_progress_ < std::chrono::seconds(10)) return;
    last_progress_ = now;
    std::cerr << "actor " << opt_.id << ": " << std::fixed << std::setprecision(0)
              << last_steps_per_s_ << " env-steps/s, " << env_steps_ << " steps, " << chunks_sent_
              << " chunks, " << episodes_ << " episodes, policy v" << policy_version_
              << " encoder v" << encoder_version_ << ", level " << level_ << ", "
              << pool_.worlds_generated() << " worlds (" << pool_.world_regenerations()
              << " unsolvable draws regenerated, checks " << std::setprecision(1)
              << static_cast<double>(pool_.world_check_ns()) * 1e-6 /
                     std::max<std::uint64_t>(1, pool_.worlds_generated())
              << " ms per world)\n";
  }

  Config cfg_;
  ActorOptions opt_;
  // Recreated by reconnect(), so both live on the heap.
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<ActorEndpoints> io_;
  Clock::time_point last_write_ok_ = Clock::now(), last_heard_ = Clock::now();
  int reconnects_ = 0;
  EnvPool pool_;
  messages::WeightsSlot policy_slot_, encoder_slot_;
  LearnerFollower follower_;  // whose control and weights are applied
  std::uint64_t refused_control_ = 0, refused_weights_ = 0;
  std::map<std::string, Clock::time_point> refusal_logged_;  // by cause: when last logged
  // The newest samples refused as another learner's, and when (weights: policy, encoder).
  template <class M>
  struct Refused {
    M sample;
    Clock::time_point at;
  };
  std::optional<Refused<msg::Control>> pending_control_;
  std::array<std::optional<Refused<msg::Weights>>, 2> pending_weights_;
  std::unique_ptr<nets::PolicyInference> policy_;
  std::unique_ptr<nets::EncoderInference> encoder_;
  std::mt19937_64 rng_;
  int B_ = 0;
  int level_ = 0;
  nets::EncoderPrecision encoder_precision_;  // actor.encoder_precision, resolved for this CPU
  float review_fraction_ = 0.f;
  std::uint64_t controls_rejected_ = 0;  // malformed control samples ignored
  std::string hostname_;
  std::vector<float> obs_, latent_, mean_, value_, actions_;
  bool mirror_ = false;         // chunks carry z_m: ppo.mirror_coef > 0 or policy.symmetric
  bool symmetric_ = false;      // policy.symmetric: act with the symmetrised policy
  bool mirror_stream_ = false;  // the policy runs on the mirror images too
  std::vector<float> flipped_, mirror_latent_;  // the flipped images, their mu
  int H_ = 0;                                   // policy.recurrent's state size (0: MLP)
  std::vector<float> hidden_, scratch_hidden_;  // [B][H] the policy's state per env
  // Recurrent policy with the mirror loss: the policy's state on the mirror images and its
  // inputs [M s | z_m] (outputs unused).
  std::vector<float> mirror_obs_, mirror_hidden_, mirror_mean_, mirror_value_, scratch_state_;
  msg::ExperienceChunkV2 chunk_;
  msg::DepthFrame frame_;
  msg::ControlCommand command_ = msg::PAUSE;
  bool have_control_ = false;
  bool announced_ = false;
  std::uint64_t control_seq_ = 0;
  std::uint32_t sync_chunks_ = 0;
  std::uint64_t control_policy_version_ = 0;
  std::uint32_t sent_this_version_ = 0;
  std::uint64_t policy_version_ = 0, encoder_version_ = 0, obs_encoder_version_ = 0;
  std::uint64_t chunk_seq_ = 0, depth_seq_ = 0, beat_seq_ = 0, depth_env_ = 0;
  std::uint64_t env_steps_ = 0, beat_steps_ = 0, episodes_ = 0, chunks_sent_ = 0;
  std::uint64_t weights_rejected_ = 0;
  std::uint64_t newest_policy_seen_ = 0;
  std::uint64_t depth_frames_written_ = 0;  // includes versions that failed to load
  int depth_budget_ = 0;
  float last_steps_per_s_ = 0;
  Clock::time_point last_beat_{}, last_progress_ = Clock::now();
  // Wall time of the loop's stages since start_timing() [ns]; env is the whole pool step
  // (physics and render are the pool's own counters within it).
  struct {
    std::uint64_t env = 0, encoder = 0, policy = 0, dds = 0, wait = 0;
  } stage_ns_;
  std::uint64_t timing_start_ns_ = 0, render0_ns_ = 0, physics0_ns_ = 0;
  std::uint64_t timing_steps0_ = 0, timing_chunks0_ = 0;
  static constexpr std::chrono::seconds kTimingWritePeriod{10};
  Clock::time_point last_timing_write_ = Clock::now();
};

}  // namespace

int run_actor(const Config& cfg, const ActorOptions& options) {
  if (options.cpu >= 0) pin_to_core(options.cpu, "actor --cpu");
  nets::set_torch_threads(1);
  Actor actor(cfg, options);
  return actor.run();
}

void register_actor_command(cli::CommandRegistry& registry) {
  auto o = std::make_shared<ActorOptions>();
  CLI::App& cmd =
      registry.add(nullptr, "actor", "run one actor process: step envs, act, stream experience",
                   [o](const Config& cfg) { return run_actor(cfg, *o); });
  cmd.add_option("--id", o->id, "actor id (unique per run)")->check(CLI::Range(0, 1 << 20));
  cmd.add_option("--cpu", o->cpu, "pin the process to this core")->check(CLI::Range(0, 4095));
  cmd.add_option("--max-seconds", o->max_seconds, "stop after this long (0: until stopped)")
      ->check(CLI::Range(0.0, 1e9));
  cmd.add_option("--timing-json", o->timing_json,
                 "at exit, write the loop's wall time by stage (render, physics, encoder, "
                 "policy, DDS, ...) and its env steps here (navrl bench e2e reads it)");
}

}  // namespace navrl::actors
