#include "learner/training_state.h"

#include <iostream>
#include <sstream>

#include "config/config_io.h"
#include "learner/checkpoint.h"
#include "learner/learner.h"
#include "messages/episode_outcome.h"
#include "nets/net_blob.h"
#include "nets/policy_inference.h"
#include "sim/layout.h"
#include "util/sections.h"

namespace navrl::learner {

namespace {

VaeConfig finetune_config(const Config& cfg) {
  VaeConfig v = cfg.vae;
  v.lr = cfg.learner.vae_lr;
  return v;
}

// The VAE of the encoder the policy was trained with, or (before any update, or if that
// encoder is no longer kept) the current one.
std::vector<std::uint8_t> trained_vae(
    const std::map<std::uint64_t, std::vector<std::uint8_t>>& kept, std::uint64_t version,
    const VaeTrainer& vae) {
  const auto it = kept.find(version);
  return it != kept.end() ? it->second : vae.model_blob();
}

}  // namespace

TrainingState::TrainingState(const Config& cfg)
    : cfg_(cfg),
      ppo_(cfg.ppo, static_cast<std::uint64_t>(cfg.run.seed), cfg.policy.hidden_units(),
           cfg.policy.symmetric),
      vae_(cfg.sim.camera_height, cfg.sim.camera_width, finetune_config(cfg),
           static_cast<std::uint64_t>(cfg.run.seed) + 1, cfg.sim.camera_max_range_m),
      reservoir_(static_cast<std::size_t>(cfg.learner.reservoir_frames),
                 static_cast<std::size_t>(cfg.sim.camera_width) * cfg.sim.camera_height),
      finetune_(vae_, cfg.learner),
      window_(static_cast<std::size_t>(cfg.learner.episode_window)),
      curriculum_(cfg.sim.level, cfg.learner.max_level, cfg.learner.promote_metric,
                  cfg.learner.promote_threshold,
                  static_cast<std::size_t>(cfg.learner.promote_window)),
      progress_(cfg.train, cfg.learner, std::cerr),
      rng_(static_cast<std::uint64_t>(cfg.run.seed) ^ 0x1EA7E5ULL) {
  // Fine-tuning of a denoising VAE noises the reservoir's clean frames the same way.
  configure_denoising(vae_, cfg, cfg.sim.camera_max_range_m,
                      static_cast<std::uint64_t>(cfg.run.seed) ^ 0xD15EA5EULL);
}

void TrainingState::load_vae() {
  const std::string path = cfg_.learner.vae.empty() ? reference_vae_path(cfg_) : cfg_.learner.vae;
  if (path.empty()) {
    throw std::runtime_error(
        "learner: no VAE given (learner.vae) and no reference VAE for " +
        std::to_string(cfg_.sim.camera_width) + "x" + std::to_string(cfg_.sim.camera_height) +
        " in deploy/models/; pretrain one with 'navrl dataset' + 'navrl vae-train' (navrl "
        "train does this itself)");
  }
  try {
    vae_.load_model(read_file(path));
  } catch (const std::exception& e) {
    throw std::runtime_error("learner: cannot load VAE '" + path + "': " + e.what());
  }
  std::cerr << "learner: VAE from " << path << "\n";
}

void TrainingState::restore(const std::string& path) {
  const LearnerCheckpoint c = read_checkpoint(path);
  const LearnerCounters& n = c.counters;
  ppo_.restore(c.ppo);
  vae_.restore(c.vae);
  iteration_ = n.iteration;
  policy_version_ = n.policy_version;
  encoder_version_ = n.encoder_version;
  env_steps_ = n.env_steps;
  episodes_ = n.episodes;
  curriculum_.restore(c.curriculum);
  window_.restore(c.episode_window);
  wall_offset_s_ = n.wall_s;
  finetune_.set_rounds(n.vae_rounds);
  reservoir_.restore(n.reservoir_count, n.frames_seen, n.reservoir_range_mm, c.reservoir, path);
  vae_round_pending_ = n.vae_round_pending;
  policy_encoder_version_ = n.policy_encoder_version;
  best_validation_ = n.best_validation;
  best_validation_iteration_ = n.best_validation_iteration;
  if (!c.policy_vae.empty()) vae_by_encoder_[policy_encoder_version_] = c.policy_vae;
  progress_.restore(n.passed);
  std::istringstream rng(c.rng);
  if (!(rng >> rng_)) throw std::runtime_error(path + ": the learner RNG state is malformed");
  VaeTrainer::set_global_rng_state(c.torch_rng);
}

void TrainingState::init_from(const std::string& path) {
  nets::PolicyFile f;
  try {
    f = nets::read_policy_file(path);
  } catch (const std::exception& e) {
    throw std::runtime_error("learner.init_from: cannot read a policy file or checkpoint: " +
                             std::string(e.what()));
  }
  if (f.trainer.empty()) {
    throw std::runtime_error("learner.init_from '" + path +
                             "': the file holds a policy without its PPO trainer state (Adam, "
                             "normaliser counts, lr); expected a learner checkpoint or a policy "
                             "file written by this version of the learner");
  }
  try {
    const bool mlp = nets::blob_architecture(f.policy) == nets::kPolicyArchitecture;
    if (mlp && ppo_.rnn_units() > 0) {
      ppo_.restore_from_mlp(f.trainer);
      std::cerr
          << "learner: GRU policy warm-started from the MLP policy of " << path
          << " (acts as it until the GRU's inputs to the trunk grow; Adam moments carried over)\n";
    } else {
      ppo_.restore(f.trainer);
    }
    vae_.load_model(f.vae_model);
  } catch (const std::exception& e) {
    throw std::runtime_error("learner.init_from '" + path + "': " + e.what());
  }
  if (cfg_.learner.init_sigma_min > 0) {
    const auto before = ppo_.raise_sigma(cfg_.learner.init_sigma_min);
    std::cerr << "learner: policy sigma (forward, vertical, yaw) " << before[0] << ", " << before[1]
              << ", " << before[2] << " raised to at least " << cfg_.learner.init_sigma_min
              << " (learner.init_sigma_min)\n";
  }
  const auto counter = [&](const std::string& key, double fallback) {
    const auto it = f.counters.find(key);
    return it == f.counters.end() ? fallback : it->second;
  };
  iteration_ = static_cast<std::uint64_t>(counter("iteration", 0));
  policy_version_ = static_cast<std::uint64_t>(counter("policy_version", 0));
  // A checkpoint's encoder_version may be newer than its policy's; the VAE read is the policy's.
  encoder_version_ =
      static_cast<std::uint64_t>(counter("policy_encoder_version", counter("encoder_version", 0)));
  policy_encoder_version_ = encoder_version_;
  env_steps_ = static_cast<std::uint64_t>(counter("env_steps", 0));
  wall_offset_s_ = counter("wall_s", 0);
  curriculum_.set_level(static_cast<int>(counter("level", cfg_.sim.level)));
  std::map<int, LevelPassed> passed;
  for (int level = 0; level < sim::kNumLevels; ++level) {
    const std::string p = "passed_" + std::to_string(level);
    if (f.counters.count(p + "_wall_s")) {
      passed[level] = {counter(p + "_wall_s", 0), counter(p + "_env_steps", 0)};
    }
  }
  progress_.restore(std::move(passed));
  std::cerr << "learner: starting from " << path << ": iteration " << iteration_ << ", level "
            << curriculum_.level() << ", " << env_steps_ << " env steps, encoder v"
            << encoder_version_ << "\n";
}

void TrainingState::save(const std::string& path, double wall_s, bool vae_round_pending) const {
  LearnerCheckpoint c;
  LearnerCounters& n = c.counters;
  n.iteration = iteration_;
  n.policy_version = policy_version_;
  n.encoder_version = encoder_version_;
  n.env_steps = env_steps_;
  n.episodes = episodes_;
  n.vae_rounds = finetune_.rounds();
  n.frames_seen = reservoir_.seen();
  n.reservoir_count = reservoir_.size();
  n.reservoir_range_mm = reservoir_.range_mm();
  n.vae_round_pending = vae_round_pending;
  n.policy_encoder_version = policy_encoder_version_;
  n.best_validation = best_validation_;
  n.best_validation_iteration = best_validation_iteration_;
  n.level = curriculum_.level();
  n.wall_s = wall_s;
  n.passed = progress_.passed();
  c.ppo = ppo_.checkpoint();
  c.vae = vae_.checkpoint();
  c.policy_vae = trained_vae(vae_by_encoder_, policy_encoder_version_, vae_);
  std::ostringstream rng;
  rng << rng_;
  c.rng = rng.str();
  c.torch_rng = VaeTrainer::global_rng_state();
  c.reservoir = reservoir_.frame_bytes();
  c.episode_window = window_.serialize();
  c.curriculum = curriculum_.serialize();
  c.config_yaml = to_yaml(cfg_);
  write_checkpoint(path, c);
}

void TrainingState::adopt_versions(std::uint64_t max_policy, std::uint64_t max_encoder) {
  policy_version_ = std::max(policy_version_, max_policy) + 1;
  encoder_version_ = std::max(encoder_version_, max_encoder) + 1;
}

void TrainingState::apply_episode(const msg::EpisodeEnd& e) {
  EpisodeRecord r;
  r.level = static_cast<int>(e.curriculum_level());
  r.outcome = *messages::from_message(e.outcome());  // admission checked it
  r.goal_reached = e.goal_reached();
  r.episode_return = e.episode_return();
  r.length_steps = static_cast<int>(e.length_steps());
  r.final_goal_distance_m = e.final_goal_distance_m();
  window_.add(r);
  curriculum_.add(r);
  ++episodes_;
  return_by_encoder_.add(e.encoder_version(), r.episode_return);
}

void TrainingState::add_frame(const msg::DepthFrame& f) {
  reservoir_.add(f.depth_mm().data(), f.max_range_mm(), rng_);
}

PpoStats TrainingState::update(const PpoBatch& batch, std::uint64_t encoder_version) {
  env_steps_ += batch.size();
  const PpoStats s = ppo_.update(batch);
  ++iteration_;
  ++policy_version_;
  policy_encoder_version_ = encoder_version;
  return s;
}

void TrainingState::record_published_encoder() {
  vae_by_encoder_[encoder_version_] = vae_.model_blob();
  // Chunks of an older encoder than the previous one are dropped (learner/experience.h).
  while (vae_by_encoder_.size() > 2) vae_by_encoder_.erase(vae_by_encoder_.begin());
}

nets::PolicyFile TrainingState::policy_file(double wall_s) const {
  nets::PolicyFile p;
  p.policy = ppo_.averaged_policy_blob();
  p.vae_model = trained_vae(vae_by_encoder_, policy_encoder_version_, vae_);
  p.config_yaml = to_yaml(cfg_);
  p.counters = {{"iteration", static_cast<double>(iteration_)},
                {"policy_version", static_cast<double>(policy_version_)},
                {"encoder_version", static_cast<double>(policy_encoder_version_)},
                {"env_steps", static_cast<double>(env_steps_)},
                {"level", static_cast<double>(curriculum_.level())},
                {"wall_s", wall_s},
                {"ema_decay", cfg_.ppo.ema_decay}};
  p.trainer = ppo_.checkpoint();
  for (const auto& [level, at] : progress_.passed()) {
    p.counters["passed_" + std::to_string(level) + "_wall_s"] = at.wall_s;
    p.counters["passed_" + std::to_string(level) + "_env_steps"] = at.env_steps;
  }
  return p;
}

std::optional<VaeLossValues> TrainingState::finish_vae_round(bool wait) {
  std::optional<VaeLossValues> v = finetune_.finish(wait);
  if (!v) return v;
  // DESIGN.md §6: the round's effect on the policy, as the mean return of the episodes
  // flown with the encoder before the previous round and since it.
  std::cerr << "learner: VAE round " << finetune_.rounds() << " done: mean return with encoder v"
            << encoder_version_ - 1 << " " << return_by_encoder_.describe(encoder_version_ - 1)
            << ", with v" << encoder_version_ << " "
            << return_by_encoder_.describe(encoder_version_) << "; publishing v"
            << encoder_version_ + 1 << "\n";
  ++encoder_version_;
  return v;
}

void TrainingState::fill(IterationReport& r) const {
  r.iteration = iteration_;
  r.env_steps = env_steps_;
  r.episodes = episodes_;
  r.policy_version = policy_version_;
  r.encoder_version = encoder_version_;
  r.level = curriculum_.level();
  r.level_success_rate = curriculum_.success_rate();
  r.level_episodes = curriculum_.episodes_at_level();
  r.outcomes = window_.rates();
  r.depth_frames = reservoir_.size();
  r.vae_rounds = finetune_.rounds();
  r.demotions = progress_.demotions();
}

}  // namespace navrl::learner
