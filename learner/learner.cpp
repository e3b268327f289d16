#include "learner/learner.h"

#include <sched.h>
#include <torch/torch.h>  // only for the default generator's state in checkpoints

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <future>
#include <iomanip>
#include <iostream>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <thread>
#include <tuple>

#include "cli/app.h"
#include "config/config_io.h"
#include "learner/episode_stats.h"
#include "learner/experience.h"
#include "learner/learner_endpoints.h"
#include "learner/log_feed.h"
#include "learner/metrics.h"
#include "learner/ppo.h"
#include "learner/vae_trainer.h"
#include "log/log_commands.h"
#include "messages/experience_layout.h"
#include "messages/weights_codec.h"
#include "nets/policy_inference.h"
#include "util/clock.h"
#include "util/duration.h"
#include "util/flat_json.h"
#include "util/hash.h"
#include "util/paths.h"
#include "util/sections.h"
#include "util/stop.h"

namespace navrl::learner {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::string reference_vae_path(const Config& cfg) {
  const std::string name = "deploy/models/vae_" + std::to_string(cfg.sim.camera_width) + "x" +
                           std::to_string(cfg.sim.camera_height) + ".blob";
  const std::string found = find_project_path(name);
  return fs::exists(found) ? found : "";
}

namespace {

const std::vector<std::string> kColumns = {"iteration",         "wall_s",
                                           "env_steps",         "level",
                                           "timeout_rate",      "goal_reached_rate",
                                           "collision_rate",    "out_of_bounds_rate",
                                           "mean_return",       "mean_length",
                                           "episodes",          "level_success_rate",
                                           "level_episodes",    "policy_version",
                                           "encoder_version",   "actor_loss",
                                           "critic_loss",       "bounds_loss",
                                           "entropy",           "kl",
                                           "clip_fraction",     "lr",
                                           "batch_steps",       "chunks",
                                           "env_steps_per_s",   "update_s",
                                           "iteration_s",       "actors_alive",
                                           "dropped_total",     "dropped_stale",
                                           "dropped_malformed", "mean_policy_lag",
                                           "depth_frames",      "vae_loss",
                                           "vae_anchor"};

std::uint64_t wall_us() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::microseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}

EpisodeOutcome outcome_of(msg::EpisodeOutcome o) {
  switch (o) {
    case msg::COLLISION:
      return EpisodeOutcome::kCollision;
    case msg::OUT_OF_BOUNDS:
      return EpisodeOutcome::kOutOfBounds;
    default:
      return EpisodeOutcome::kTimeout;
  }
}

struct ActorInfo {
  Clock::time_point last_seen;
  msg::ActorStatus status;
};

// Key=value text for the counters of a checkpoint.
std::string counters_text(const std::map<std::string, double>& m) {
  std::ostringstream os;
  os << std::hexfloat;
  for (const auto& [k, v] : m) os << k << ' ' << v << '\n';
  return os.str();
}

std::map<std::string, double> parse_counters(const std::string& text) {
  std::map<std::string, double> m;
  std::istringstream is(text);
  std::string k, v;
  while (is >> k >> v) m[k] = std::strtod(v.c_str(), nullptr);
  return m;
}

class Learner {
 public:
  // With a log feed (--from-log) the learner trains on the log and publishes under its
  // own run id, so a recorded run that still goes on is left alone.
  Learner(const Config& cfg, const LearnerOptions& opt, std::unique_ptr<LogFeed> feed)
      : cfg_(cfg),
        opt_(opt),
        dir_(cfg.run.run_dir),
        feed_(std::move(feed)),
        participant_(participant_run(cfg, feed_.get()), cfg.dds),
        io_(participant_),
        ppo_(cfg.ppo, static_cast<std::uint64_t>(cfg.run.seed)),
        vae_(cfg.sim.camera_height, cfg.sim.camera_width, finetune_config(cfg),
             static_cast<std::uint64_t>(cfg.run.seed) + 1, cfg.sim.camera_max_range_m),
        gate_(cfg.run.run_id, cfg.ppo),
        window_(static_cast<std::size_t>(cfg.learner.episode_window)),
        curriculum_(cfg.sim.level, cfg.learner.max_level, cfg.learner.promote_metric,
                    cfg.learner.promote_threshold,
                    static_cast<std::size_t>(cfg.learner.promote_window)),
        rng_(static_cast<std::uint64_t>(cfg.run.seed) ^ 0x1EA7E5ULL) {
    waitset_.add(io_.experience);
    waitset_.add(io_.episode_end);
    waitset_.add(io_.status);
    waitset_.add(io_.depth);
    px_ = static_cast<std::size_t>(cfg.sim.camera_width) * cfg.sim.camera_height;
  }

  int run() {
    fs::create_directories(dir_ / "checkpoints");
    save_config(cfg_, (dir_ / "config.yaml").string());
    double keep_rows = -1;
    if (opt_.resume) {
      restore_checkpoint();
      keep_rows = iteration_;
    } else {
      load_vae();
    }
    if (opt_.level >= 0) curriculum_.set_level(opt_.level);
    metrics_ = std::make_unique<MetricsLog>((dir_ / "metrics.csv").string(), kColumns, keep_rows);
    std::cerr << "learner: run '" << cfg_.run.run_id << "' in " << dir_.string() << ", "
              << participant_.description() << ", ppo " << cfg_.ppo.mode << ", "
              << cfg_.ppo.steps_per_iteration << " steps/iteration, level " << curriculum_.level()
              << (opt_.resume ? " (resumed)" : "") << "\n";

    adopt_running_actors();
    broadcast_encoder();
    broadcast_policy();
    broadcast_control(msg::RUN);
    start_ = Clock::now();
    if (vae_round_pending_) start_vae_round();  // the round the checkpoint was taken before
    const int code = loop();
    if (feed_) {
      std::cerr << "learner: from log: the policy matched the recorded weights at " << log_matched_
                << " of " << log_compared_ << " versions";
      if (feed_->malformed()) std::cerr << " (" << feed_->malformed() << " malformed samples)";
      std::cerr << "\n";
    }
    broadcast_control(msg::STOP);
    save_checkpoint();
    metrics_->plot((dir_ / "plots" / "training.png").string());
    write_summary();
    io_.control.wait_for_acknowledgments(std::chrono::seconds(2));
    std::cout << "learner: " << stop_reason_ << " after " << iteration_ << " iterations, "
              << env_steps_ << " env steps, " << format_duration(wall_s()) << "; results in "
              << dir_.string() << " (metrics.csv, plots/training.png, summary.json, "
              << "checkpoints/latest.ckpt)" << std::endl;
    return code;
  }

 private:
  static RunConfig participant_run(const Config& cfg, const LogFeed* feed) {
    RunConfig run = cfg.run;
    if (feed) run.run_id = cfg.run.run_id + "-from-log";
    return run;
  }

  static VaeConfig finetune_config(const Config& cfg) {
    VaeConfig v = cfg.vae;
    v.lr = cfg.learner.vae_lr;
    return v;
  }

  double wall_s() const {
    return wall_offset_s_ + std::chrono::duration<double>(Clock::now() - start_).count();
  }

  void load_vae() {
    std::string path = cfg_.learner.vae;
    if (path.empty()) path = reference_vae_path(cfg_);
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

  // A learner restarted while actors kept running must publish versions newer than what
  // the actors hold, or they would refuse its weights as stale.
  void adopt_running_actors() {
    const auto until = feed_ ? Clock::now()
                             : Clock::now() + std::chrono::milliseconds(
                                                  static_cast<int>(1.5 * cfg_.actor.heartbeat_ms));
    while (Clock::now() < until && !stop_requested()) {
      io_.status.wait_for_data(std::chrono::milliseconds(50));
      drain_status();
    }
    std::uint64_t max_policy = 0, max_encoder = 0;
    for (const auto& [id, a] : actors_) {
      max_policy = std::max(max_policy, a.status.policy_version());
      max_encoder = std::max(max_encoder, a.status.encoder_version());
    }
    if (!actors_.empty()) {
      std::cerr << "learner: " << actors_.size() << " actor(s) already running (policy v"
                << max_policy << ")\n";
    }
    policy_version_ = std::max(policy_version_, max_policy) + 1;
    encoder_version_ = std::max(encoder_version_, max_encoder) + 1;
  }

  // Weights and control must arrive (actors wait for them): a failed write is retried and
  // reported.
  template <class W, class M>
  void write_checked(W& writer, const M& m, const char* what) {
    for (int attempt = 1; attempt <= 3; ++attempt) {
      if (writer.write(m)) return;
      std::cerr << "learner: writing " << what << " failed (" << writer.last_error()
                << "), attempt " << attempt << "/3\n";
    }
  }

  void broadcast_policy() {
    write_checked(io_.weights,
                  messages::make_weights(cfg_.run.run_id, msg::POLICY, policy_version_,
                                         PpoTrainer::architecture(), ppo_.policy_blob()),
                  "policy weights");
  }

  void broadcast_encoder() {
    write_checked(io_.weights,
                  messages::make_weights(cfg_.run.run_id, msg::ENCODER, encoder_version_,
                                         vae_.encoder_architecture(), vae_.encoder_blob()),
                  "encoder weights");
  }

  std::uint32_t sync_chunks() const {
    if (cfg_.ppo.mode != "sync") return 0;
    std::uint64_t envs = 0;
    for (const auto& [id, a] : actors_) envs += a.status.num_envs();
    if (envs == 0) envs = static_cast<std::uint64_t>(cfg_.actor.num_envs);
    const std::uint64_t per = envs * static_cast<std::uint64_t>(cfg_.ppo.horizon);
    return static_cast<std::uint32_t>(
        std::max<std::uint64_t>(1, (cfg_.ppo.steps_per_iteration + per - 1) / per));
  }

  void broadcast_control(msg::ControlCommand command) {
    msg::Control c;
    c.run_id(cfg_.run.run_id);
    c.sequence_number(std::max(control_seq_ + 1, wall_us()));
    control_seq_ = c.sequence_number();
    c.stamp_ns(steady_ns());
    c.command(command);
    c.curriculum_level(static_cast<std::uint32_t>(curriculum_.level()));
    c.target_actor(-1);
    c.sync_chunks(sync_chunks());
    c.policy_version(policy_version_);
    sent_sync_chunks_ = c.sync_chunks();
    write_checked(io_.control, c, "control");
  }

  void drain_status() {
    msg::ActorStatus s;
    while (io_.status.take(s)) {
      if (s.run_id() != cfg_.run.run_id) continue;
      auto [it, fresh] = actors_.try_emplace(s.actor_id());
      if (fresh) {
        std::cerr << "learner: actor " << s.actor_id() << " joined (" << s.hostname() << " pid "
                  << s.pid() << ", " << s.num_envs() << " envs)\n";
      }
      it->second.last_seen = Clock::now();
      it->second.status = s;
      if (s.state() == msg::STOPPING) {
        std::cerr << "learner: actor " << s.actor_id() << " stopped\n";
        contributing_.erase(s.actor_id());
        actors_.erase(it);
      }
    }
    const auto now = Clock::now();
    for (auto it = actors_.begin(); it != actors_.end();) {
      if (now - it->second.last_seen >
          std::chrono::duration<double>(cfg_.learner.actor_timeout_s)) {
        std::cerr << "learner: actor " << it->first << " silent for "
                  << cfg_.learner.actor_timeout_s << " s, counted as gone\n";
        contributing_.erase(it->first);
        it = actors_.erase(it);
      } else {
        ++it;
      }
    }
  }

  bool sync() const { return cfg_.ppo.mode == "sync"; }

  // Episode ends and depth frames are applied at once in async mode. In sync mode they are
  // held and applied at the update in (version, actor, index) order once every record the
  // iteration's chunks announce has arrived (settle_sync_records), so metrics, curriculum
  // and reservoir do not depend on arrival timing.
  void drain_episodes() {
    msg::EpisodeEnd e;
    while (io_.episode_end.take(e)) accept_episode(e);
  }

  // An episode end from DDS or a log: counted as dropped, held for the sync update, or
  // applied at once.
  void accept_episode(msg::EpisodeEnd& e) {
    if (e.run_id() != cfg_.run.run_id) {
      ++dropped_episodes_;
    } else if (sync()) {
      held_episodes_.push_back(std::move(e));
    } else {
      apply_episode(e);
    }
  }

  void apply_episode(const msg::EpisodeEnd& e) {
    EpisodeRecord r;
    r.level = static_cast<int>(e.curriculum_level());
    r.outcome = outcome_of(e.outcome());
    r.goal_reached = e.goal_reached();
    r.episode_return = e.episode_return();
    r.length_steps = static_cast<int>(e.length_steps());
    r.final_goal_distance_m = e.final_goal_distance_m();
    window_.add(r);
    curriculum_.add(r);
    ++episodes_;
    auto& [sum, n] = return_by_encoder_[e.encoder_version()];
    sum += r.episode_return;
    ++n;
  }

  void drain_depth() {
    msg::DepthFrame f;
    while (io_.depth.take(f)) accept_frame(f);
  }

  // A depth frame from DDS or a log, like accept_episode.
  void accept_frame(msg::DepthFrame& f) {
    if (f.run_id() != cfg_.run.run_id || !messages::check_depth_frame(f).empty() ||
        f.width() != static_cast<std::uint32_t>(cfg_.sim.camera_width) ||
        f.height() != static_cast<std::uint32_t>(cfg_.sim.camera_height)) {
      ++dropped_depth_;
    } else if (sync()) {
      held_frames_.push_back(std::move(f));
    } else {
      add_to_reservoir(f);
    }
  }

  // Reservoir sampling (Algorithm R): every frame seen has equal chance to be kept.
  void add_to_reservoir(const msg::DepthFrame& f) {
    const std::size_t cap = static_cast<std::size_t>(cfg_.learner.reservoir_frames);
    std::size_t slot = reservoir_count_;
    if (reservoir_count_ >= cap) {
      slot = std::uniform_int_distribution<std::uint64_t>(0, frames_seen_)(rng_);
    }
    ++frames_seen_;
    if (slot >= cap) return;
    if (slot >= reservoir_count_) {
      reservoir_.resize((reservoir_count_ + 1) * px_);
      ++reservoir_count_;
    }
    std::copy(f.depth_mm().begin(), f.depth_mm().end(),
              reservoir_.begin() + static_cast<long>(slot * px_));
    reservoir_range_mm_ = f.max_range_mm();
  }

  void settle_sync_records() {
    std::map<std::uint32_t, std::uint64_t> want_episodes, want_frames;
    std::uint64_t version = 0;
    for (const msg::ExperienceChunk& c : pending_) {
      version = std::max(version, c.policy_version());
      std::uint64_t ends = 0;
      for (std::size_t i = 0; i < c.terminated().size(); ++i) {
        ends += c.terminated()[i] || c.truncated()[i];
      }
      want_episodes[c.actor_id()] += ends;
      want_frames[c.actor_id()] += c.depth_frames();
    }
    auto complete = [&]() {
      std::map<std::uint32_t, std::uint64_t> eps, frames;
      for (const auto& e : held_episodes_) eps[e.actor_id()] += e.policy_version() == version;
      for (const auto& f : held_frames_) frames[f.actor_id()] += f.policy_version() == version;
      for (const auto& [a, n] : want_episodes)
        if (eps[a] < n) return false;
      for (const auto& [a, n] : want_frames)
        if (frames[a] < n) return false;
      return true;
    };
    // Episode ends are reliable and kept; depth frames are samples (KEEP_LAST) that a
    // burst can overwrite, so the wait is short.
    const auto deadline = Clock::now() + std::chrono::seconds(2);
    while (!complete() && !stop_requested()) {
      if (Clock::now() > deadline) {
        ++incomplete_settles_;
        std::cerr << "learner: sync iteration " << iteration_ + 1 << ": episode ends or depth "
                  << "frames announced by its chunks did not all arrive within 2 s; going on "
                  << "without (this iteration's metrics may differ from a rerun)\n";
        break;
      }
      // Not the wait set: a chunk waiting for the next iteration would wake it at once.
      io_.episode_end.wait_for_data(std::chrono::milliseconds(5));
      drain_episodes();
      drain_depth();
    }
    auto key_e = [](const msg::EpisodeEnd& e) {
      return std::make_tuple(e.policy_version(), e.actor_id(), e.episode_index());
    };
    auto key_f = [](const msg::DepthFrame& f) {
      return std::make_tuple(f.policy_version(), f.actor_id(), f.sequence_number());
    };
    std::sort(held_episodes_.begin(), held_episodes_.end(),
              [&](const auto& a, const auto& b) { return key_e(a) < key_e(b); });
    std::sort(held_frames_.begin(), held_frames_.end(),
              [&](const auto& a, const auto& b) { return key_f(a) < key_f(b); });
    std::size_t ne = 0, nf = 0;
    for (; ne < held_episodes_.size() && held_episodes_[ne].policy_version() <= version; ++ne) {
      apply_episode(held_episodes_[ne]);
    }
    for (; nf < held_frames_.size() && held_frames_[nf].policy_version() <= version; ++nf) {
      add_to_reservoir(held_frames_[nf]);
    }
    held_episodes_.erase(held_episodes_.begin(), held_episodes_.begin() + static_cast<long>(ne));
    held_frames_.erase(held_frames_.begin(), held_frames_.begin() + static_cast<long>(nf));
  }

  // Takes chunks until the iteration is full; the rest wait in the reader for the next one
  // (and face the version check again then).
  // In sync mode every admitted chunk is of the current version and all of them belong to
  // the iteration (see iteration_full), so none is left out depending on arrival order.
  void drain_experience() {
    msg::ExperienceChunk c;
    const auto target = static_cast<std::uint64_t>(cfg_.ppo.steps_per_iteration);
    while ((sync() || pending_steps_ < target) && io_.experience.take(c)) accept_chunk(c);
  }

  // A chunk from DDS or a log through the gate into the pending iteration.
  void accept_chunk(msg::ExperienceChunk& c) {
    const std::string why = gate_.admit(c, policy_version_, encoder_version_);
    if (!why.empty()) {
      if (why != "stale_policy" && why != "stale_encoder") {
        std::cerr << "learner: dropped a chunk (" << why << "): " << gate_.last_detail() << "\n";
      }
      return;
    }
    if (pending_.empty()) first_chunk_ = Clock::now();
    last_progress_ = Clock::now();
    if (contributing_.insert(c.actor_id()).second) {
      std::cerr << "learner: actor " << c.actor_id() << " contributing (first chunk accepted "
                << "since it joined)\n";
    }
    pending_steps_ += static_cast<std::uint64_t>(c.num_steps()) * c.num_envs();
    lag_sum_ += static_cast<double>(policy_version_ - c.policy_version());
    pending_.push_back(std::move(c));
  }

  // --from-log: what the actors sent, as recorded. Records (episode ends, depth frames) of
  // the versions acted so far go in first, then chunks: sync takes every recorded chunk of
  // the current version (the recorded learner waited for exactly those), async takes
  // chunks in recorded order until the iteration is full. Chunks and records of a version
  // arrive after that version's weights, so the scan stops a few versions ahead.
  void drain_log() {
    const std::uint64_t v = policy_version_;
    auto take = [v](auto& queue, auto&& use) {
      for (auto it = queue.begin(); it != queue.end();) {
        if (it->policy_version() > v + 2) break;
        if (it->policy_version() <= v) {
          use(*it);
          it = queue.erase(it);
        } else {
          ++it;
        }
      }
    };
    take(feed_->episodes(), [&](msg::EpisodeEnd& e) { accept_episode(e); });
    take(feed_->frames(), [&](msg::DepthFrame& f) { accept_frame(f); });
    if (sync()) {
      take(feed_->chunks(), [&](msg::ExperienceChunk& c) { accept_chunk(c); });
      return;
    }
    auto& chunks = feed_->chunks();
    while (!chunks.empty() &&
           pending_steps_ < static_cast<std::uint64_t>(cfg_.ppo.steps_per_iteration)) {
      accept_chunk(chunks.front());
      chunks.pop_front();
    }
  }

  // --from-log: the new policy against the one the recorded learner broadcast.
  void compare_with_log() {
    const Sha256* recorded = feed_->policy_sha(policy_version_);
    if (!recorded) return;
    const std::vector<std::uint8_t> blob = ppo_.policy_blob();
    const bool same = sha256(blob.data(), blob.size()) == *recorded;
    ++log_compared_;
    log_matched_ += same;
    if (!same && log_first_divergence_ == 0) {
      log_first_divergence_ = iteration_;
      std::cerr << "learner: from log: policy v" << policy_version_ << " after iteration "
                << iteration_ << " differs from the recorded one (first divergence)\n";
    }
  }

  // Returns the exit code.
  int loop() {
    auto last_wait_log = Clock::now();
    auto iteration_start = Clock::now();
    std::uint64_t steps_at_start = env_steps_;
    while (true) {
      if (stop_requested()) {
        stop_reason_ = "stopped by signal";
        return 0;
      }
      const std::size_t alive_before = actors_.size();
      if (feed_) {
        drain_log();
        if (!iteration_full() && feed_->chunks().empty()) {
          stop_reason_ = "experience log exhausted";
          return 0;
        }
      } else {
        waitset_.wait(std::chrono::milliseconds(100));
        drain_status();
        drain_episodes();
        drain_depth();
        drain_experience();
      }
      if (actors_.size() != alive_before && sync() && sync_chunks() != sent_sync_chunks_) {
        broadcast_control(msg::RUN);  // the chunks per actor follow the actors alive
      }
      if (const std::string reason = budget_exhausted(); !reason.empty()) {
        stop_reason_ = reason;
        return 0;
      }
      const bool full = iteration_full();
      if (sync() && pending_.empty() &&
          Clock::now() - last_progress_ >
              std::chrono::duration<double>(cfg_.learner.sync_timeout_s)) {
        // Nothing for a whole timeout: a lost weights or control sample would leave the
        // actors waiting for ever; publishing them again is harmless.
        std::cerr << "learner: no experience for " << cfg_.learner.sync_timeout_s
                  << " s; publishing policy v" << policy_version_ << " and control again\n";
        broadcast_control(msg::RUN);
        broadcast_policy();
        last_progress_ = Clock::now();
      }
      const bool sync_timed_out =
          sync() && !pending_.empty() &&
          Clock::now() - first_chunk_ > std::chrono::duration<double>(cfg_.learner.sync_timeout_s);
      if (sync_timed_out) {
        std::cerr << "learner: sync iteration " << iteration_ + 1 << " has " << pending_steps_
                  << "/" << cfg_.ppo.steps_per_iteration << " steps after "
                  << cfg_.learner.sync_timeout_s << " s; updating with what arrived\n";
      }
      if (!full && !sync_timed_out) {
        // Only when experience stopped coming (a slow iteration is not a stall).
        const auto wait = std::chrono::duration<double>(cfg_.learner.wait_log_s);
        if (Clock::now() - last_wait_log > wait && Clock::now() - last_progress_ > wait) {
          std::cerr << "learner: no experience for "
                    << format_duration(
                           std::chrono::duration<double>(Clock::now() - last_progress_).count())
                    << " (" << pending_steps_ << "/" << cfg_.ppo.steps_per_iteration << " steps, "
                    << actors_.size() << " actors alive, " << gate_.dropped_total()
                    << " chunks dropped)\n";
          last_wait_log = Clock::now();
        }
        continue;
      }
      last_wait_log = Clock::now();
      iterate(iteration_start, steps_at_start);
      if (feed_) compare_with_log();
      iteration_start = Clock::now();
      steps_at_start = env_steps_;
      if (const std::string reason = criteria_met(); !reason.empty()) {
        stop_reason_ = reason;
        return 0;
      }
    }
  }

  // Async: enough transitions. Sync: every actor alive (or seen in this iteration) has sent
  // its sync_chunks chunks of the current version.
  bool iteration_full() const {
    if (!sync()) return pending_steps_ >= static_cast<std::uint64_t>(cfg_.ppo.steps_per_iteration);
    if (pending_.empty()) return false;
    if (feed_) return true;  // drain_log took every recorded chunk of the version
    std::map<std::uint32_t, std::uint32_t> per_actor;
    for (const auto& [id, a] : actors_) per_actor[id] = 0;
    for (const msg::ExperienceChunk& c : pending_) ++per_actor[c.actor_id()];
    for (const auto& [id, n] : per_actor) {
      if (n < sent_sync_chunks_) return false;
    }
    return true;
  }

  std::string budget_exhausted() const {
    if (cfg_.train.max_minutes > 0 && wall_s() - wall_offset_s_ >= cfg_.train.max_minutes * 60) {
      return "time budget of " + format_duration(cfg_.train.max_minutes * 60) + " used";
    }
    return "";
  }

  std::string criteria_met() {
    if (!curriculum_stop_.empty()) return curriculum_stop_;
    if (cfg_.train.max_iterations > 0 &&
        iteration_ >= static_cast<std::uint64_t>(cfg_.train.max_iterations)) {
      return "reached train.max_iterations = " + std::to_string(cfg_.train.max_iterations);
    }
    if (cfg_.train.until_success > 0 &&
        curriculum_.episodes_at_level() >= static_cast<std::size_t>(cfg_.learner.promote_window) &&
        curriculum_.success_rate() >= cfg_.train.until_success) {
      return "success rate " + std::to_string(curriculum_.success_rate()) + " at level " +
             std::to_string(curriculum_.level()) + " reached train.until_success";
    }
    return "";
  }

  // Promotion (or the until-level stop) after an update, before its weights go out, so the
  // new level and the new policy reach the actors together. True if the level changed.
  bool update_curriculum() {
    if (!curriculum_.passed()) return false;
    const int level = curriculum_.level();
    if (passed_.try_emplace(level, wall_s(), static_cast<double>(env_steps_)).second) {
      std::cerr << "learner: level " << level << " passed (" << cfg_.learner.promote_metric
                << " rate " << std::fixed << std::setprecision(3) << curriculum_.success_rate()
                << " over " << curriculum_.episodes_at_level() << " episodes) after "
                << format_duration(wall_s()) << ", " << env_steps_ << " env steps\n";
    }
    if (cfg_.train.until_level >= 0 && level >= cfg_.train.until_level) {
      curriculum_stop_ = "level " + std::to_string(level) + " passed its promotion threshold";
      return false;
    }
    if (!curriculum_.promote()) return false;  // at the top level: keep training there
    std::cerr << "learner: promoted to level " << curriculum_.level() << "\n";
    return true;
  }

  void iterate(Clock::time_point iteration_start, std::uint64_t steps_at_start) {
    if (sync()) {
      std::sort(pending_.begin(), pending_.end(), [](const auto& a, const auto& b) {
        return std::make_pair(a.actor_id(), a.sequence_number()) <
               std::make_pair(b.actor_id(), b.sequence_number());
      });
    }
    if (sync()) settle_sync_records();
    batch_.clear();
    for (const msg::ExperienceChunk& c : pending_) append_chunk(c, cfg_.ppo, batch_);
    const std::size_t chunks = pending_.size();
    const double mean_lag = chunks ? lag_sum_ / static_cast<double>(chunks) : 0.0;
    pending_.clear();
    pending_steps_ = 0;
    lag_sum_ = 0;
    env_steps_ += batch_.size();

    const PpoStats s = ppo_.update(batch_);
    ++iteration_;
    ++policy_version_;
    // VAE fine-tuning: async mode trains in the background while PPO goes on (the round's
    // CPU time would otherwise stall the learner and turn the actors' chunks stale); sync
    // mode waits for it, so the encoder version changes at a reproducible iteration.
    VaeLossValues vae{};
    bool vae_round = finish_vae_round(/*wait=*/false, &vae);
    const bool vae_due = cfg_.learner.vae_every > 0 &&
                         iteration_ % static_cast<std::uint64_t>(cfg_.learner.vae_every) == 0 &&
                         reservoir_count_ >= static_cast<std::size_t>(cfg_.learner.vae_batch) &&
                         !vae_job_.valid();
    if (vae_due && sync()) {
      start_vae_round();
      vae_round = finish_vae_round(/*wait=*/true, &vae);
    }
    const bool promoted = update_curriculum();
    // The checkpoint precedes an async round (saving never waits for one) and records that
    // the round is due, so a resumed run starts it first.
    if (cfg_.learner.checkpoint_every > 0 &&
        iteration_ % static_cast<std::uint64_t>(cfg_.learner.checkpoint_every) == 0) {
      save_checkpoint(/*vae_round_pending=*/vae_due && !sync());
    }
    if (vae_due && !sync()) start_vae_round();
    // Sync actors wait for a control naming the new policy version, so every chunk of it
    // runs at the level decided here.
    if (promoted || sync()) broadcast_control(msg::RUN);
    broadcast_policy();

    const double iter_s = std::chrono::duration<double>(Clock::now() - iteration_start).count();
    const OutcomeRates o = window_.rates();
    std::map<std::string, double> row = {
        {"iteration", static_cast<double>(iteration_)},
        {"wall_s", wall_s()},
        {"env_steps", static_cast<double>(env_steps_)},
        {"level", curriculum_.level()},
        {"timeout_rate", o.timeout},
        {"goal_reached_rate", o.goal_reached},
        {"collision_rate", o.collision},
        {"out_of_bounds_rate", o.out_of_bounds},
        {"mean_return", o.mean_return},
        {"mean_length", o.mean_length},
        {"episodes", static_cast<double>(episodes_)},
        {"level_success_rate", curriculum_.success_rate()},
        {"level_episodes", static_cast<double>(curriculum_.episodes_at_level())},
        {"policy_version", static_cast<double>(policy_version_)},
        {"encoder_version", static_cast<double>(encoder_version_)},
        {"actor_loss", s.actor_loss},
        {"critic_loss", s.critic_loss},
        {"bounds_loss", s.bounds_loss},
        {"entropy", s.entropy},
        {"kl", s.kl},
        {"clip_fraction", s.clip_fraction},
        {"lr", s.lr},
        {"batch_steps", static_cast<double>(batch_.size())},
        {"chunks", static_cast<double>(chunks)},
        {"env_steps_per_s",
         static_cast<double>(env_steps_ - steps_at_start) / std::max(iter_s, 1e-9)},
        {"update_s", s.update_s},
        {"iteration_s", iter_s},
        {"actors_alive", static_cast<double>(actors_.size())},
        {"dropped_total", static_cast<double>(gate_.dropped_total())},
        {"dropped_stale", static_cast<double>(count("stale_policy") + count("stale_encoder"))},
        {"dropped_malformed", static_cast<double>(gate_.dropped_total() - count("stale_policy") -
                                                  count("stale_encoder"))},
        {"mean_policy_lag", mean_lag},
        {"depth_frames", static_cast<double>(reservoir_count_)}};
    if (vae_round) {
      row["vae_loss"] = vae.total;
      row["vae_anchor"] = vae.anchor;
    }
    metrics_->add(row);
    print_status(row, o, s, vae_round ? &vae : nullptr);
    if (iteration_ % 10 == 0) metrics_->plot((dir_ / "plots" / "training.png").string());
  }

  std::uint64_t count(const std::string& reason) const {
    const auto it = gate_.dropped().find(reason);
    return it == gate_.dropped().end() ? 0 : it->second;
  }

  // Samples the round's batches from the reservoir now (the learner's RNG, in order) and
  // trains on them in a background thread; the VaeTrainer belongs to that thread until
  // finish_vae_round() joins it.
  void start_vae_round() {
    vae_.set_anchor();  // the encoder the actors use now
    const std::size_t bs = static_cast<std::size_t>(cfg_.learner.vae_batch);
    const std::size_t steps = static_cast<std::size_t>(cfg_.learner.vae_steps);
    const float scale = 1.0f / static_cast<float>(reservoir_range_mm_);
    vae_batches_.resize(steps * bs * px_);
    for (std::size_t i = 0; i < steps * bs; ++i) {
      const std::size_t k =
          std::uniform_int_distribution<std::size_t>(0, reservoir_count_ - 1)(rng_);
      const std::uint16_t* src = reservoir_.data() + k * px_;
      float* dst = vae_batches_.data() + i * px_;
      for (std::size_t p = 0; p < px_; ++p) dst[p] = std::min(1.0f, src[p] * scale);
    }
    vae_job_ = std::async(std::launch::async, [this, bs, steps] {
      VaeLossValues last{};
      for (std::size_t step = 0; step < steps; ++step) {
        last = vae_.finetune_step(vae_batches_.data() + step * bs * px_, static_cast<int>(bs),
                                  cfg_.learner.vae_anchor);
      }
      return last;
    });
  }

  // If a round finished (or wait), publishes the new encoder; true when it did.
  bool finish_vae_round(bool wait, VaeLossValues* out) {
    if (!vae_job_.valid()) return false;
    if (!wait && vae_job_.wait_for(std::chrono::seconds(0)) != std::future_status::ready) {
      return false;
    }
    *out = vae_job_.get();
    ++vae_rounds_;
    // DESIGN.md §6: the round's effect on the policy, as the mean return of the episodes
    // flown with the encoder before the previous round and since it.
    auto mean = [&](std::uint64_t v) {
      const auto it = return_by_encoder_.find(v);
      std::ostringstream os;
      if (it == return_by_encoder_.end() || it->second.second == 0) return std::string("-");
      os << std::fixed << std::setprecision(1) << it->second.first / it->second.second << " ("
         << it->second.second << " episodes)";
      return os.str();
    };
    std::cerr << "learner: VAE round " << vae_rounds_ << " done: mean return with encoder v"
              << encoder_version_ - 1 << " " << mean(encoder_version_ - 1) << ", with v"
              << encoder_version_ << " " << mean(encoder_version_) << "; publishing v"
              << encoder_version_ + 1 << "\n";
    ++encoder_version_;
    broadcast_encoder();
    return true;
  }

  void print_status(const std::map<std::string, double>& row, const OutcomeRates& o,
                    const PpoStats& s, const VaeLossValues* vae) {
    const double w = wall_s();
    std::ostringstream line;
    line << std::fixed << "it " << iteration_ << " | " << std::setprecision(0)
         << static_cast<double>(env_steps_) / 1000.0 << "k steps " << row.at("env_steps_per_s")
         << "/s | level " << curriculum_.level() << " success " << std::setprecision(1)
         << 100 * curriculum_.success_rate() << "% (" << curriculum_.episodes_at_level()
         << " ep) | goal " << 100 * o.goal_reached << "% timeout " << 100 * o.timeout << "% coll "
         << 100 * o.collision << "% oob " << 100 * o.out_of_bounds << "% | return " << o.mean_return
         << " | kl " << std::setprecision(4) << s.kl << " lr " << std::scientific
         << std::setprecision(1) << s.lr << std::fixed << " | update " << std::setprecision(0)
         << 1000 * s.update_s << " ms | actors " << actors_.size() << " | dropped "
         << gate_.dropped_total();
    if (cfg_.train.max_minutes > 0) {
      line << " | left "
           << format_duration(std::max(0.0, cfg_.train.max_minutes * 60 - (w - wall_offset_s_)));
    }
    if (vae) {
      line << " | VAE round " << vae_rounds_ << ": loss " << std::setprecision(0) << vae->total
           << " anchor " << std::setprecision(3) << vae->anchor << " -> encoder v"
           << encoder_version_;
    }
    std::cerr << line.str() << "\n";
  }

  // --- checkpoints (DESIGN.md §9) ---
  fs::path checkpoint_path() const { return dir_ / "checkpoints" / "latest.ckpt"; }

  std::map<std::string, double> counters() const {
    std::map<std::string, double> m = {
        {"iteration", static_cast<double>(iteration_)},
        {"policy_version", static_cast<double>(policy_version_)},
        {"encoder_version", static_cast<double>(encoder_version_)},
        {"env_steps", static_cast<double>(env_steps_)},
        {"episodes", static_cast<double>(episodes_)},
        {"level", static_cast<double>(curriculum_.level())},
        {"wall_s", wall_s()},
        {"vae_rounds", static_cast<double>(vae_rounds_)},
        {"frames_seen", static_cast<double>(frames_seen_)},
        {"reservoir_count", static_cast<double>(reservoir_count_)},
        {"reservoir_range_mm", static_cast<double>(reservoir_range_mm_)},
        {"vae_round_pending", vae_round_pending_ ? 1.0 : 0.0}};
    for (const auto& [level, at] : passed_) {
      m["passed_" + std::to_string(level) + "_wall_s"] = at.first;
      m["passed_" + std::to_string(level) + "_env_steps"] = at.second;
    }
    return m;
  }

  void save_checkpoint(bool vae_round_pending = false) {
    VaeLossValues ignored;
    if (finish_vae_round(/*wait=*/true, &ignored)) {  // the VAE must not change while saved
      std::cerr << "learner: checkpoint waited for a VAE round (encoder v" << encoder_version_
                << ")\n";
    }
    vae_round_pending_ = vae_round_pending;
    std::ostringstream rng;
    rng << rng_;
    const torch::Tensor torch_rng = at::detail::getDefaultCPUGenerator().get_state();
    const auto* g = torch_rng.data_ptr<std::uint8_t>();
    std::vector<std::uint8_t> reservoir(
        reinterpret_cast<const std::uint8_t*>(reservoir_.data()),
        reinterpret_cast<const std::uint8_t*>(reservoir_.data() + reservoir_.size()));
    write_file_atomic(
        checkpoint_path().string(),
        pack_sections({{"ppo", ppo_.checkpoint()},
                       {"vae", vae_.checkpoint()},
                       {"counters", to_bytes(counters_text(counters()))},
                       {"rng", to_bytes(rng.str())},
                       {"torch_rng", std::vector<std::uint8_t>(g, g + torch_rng.numel())},
                       {"reservoir", std::move(reservoir)},
                       {"episode_window", to_bytes(window_.serialize())},
                       {"curriculum", to_bytes(curriculum_.serialize())},
                       {"config", to_bytes(to_yaml(cfg_))}}));
  }

  void restore_checkpoint() {
    const std::string path = checkpoint_path().string();
    if (!fs::exists(path)) {
      throw std::runtime_error("learner --resume: no checkpoint '" + path +
                               "' (start without --resume, or point run.run_dir at the run)");
    }
    const Sections s = unpack_sections(read_file(path), path);
    ppo_.restore(section(s, "ppo", path));
    vae_.restore(section(s, "vae", path));
    const auto c = parse_counters(to_text(section(s, "counters", path)));
    auto get = [&](const std::string& k) {
      const auto it = c.find(k);
      if (it == c.end()) throw std::runtime_error(path + ": counters lack '" + k + "'");
      return it->second;
    };
    iteration_ = static_cast<std::uint64_t>(get("iteration"));
    policy_version_ = static_cast<std::uint64_t>(get("policy_version"));
    encoder_version_ = static_cast<std::uint64_t>(get("encoder_version"));
    env_steps_ = static_cast<std::uint64_t>(get("env_steps"));
    episodes_ = static_cast<std::uint64_t>(get("episodes"));
    curriculum_.restore(to_text(section(s, "curriculum", path)));
    window_.restore(to_text(section(s, "episode_window", path)));
    wall_offset_s_ = get("wall_s");
    vae_rounds_ = static_cast<std::uint64_t>(get("vae_rounds"));
    frames_seen_ = static_cast<std::uint64_t>(get("frames_seen"));
    reservoir_count_ = static_cast<std::size_t>(get("reservoir_count"));
    reservoir_range_mm_ = static_cast<std::uint16_t>(get("reservoir_range_mm"));
    vae_round_pending_ = get("vae_round_pending") != 0;
    for (int level = 0; level <= 7; ++level) {
      const auto it = c.find("passed_" + std::to_string(level) + "_wall_s");
      if (it != c.end()) {
        passed_[level] = {it->second, c.at("passed_" + std::to_string(level) + "_env_steps")};
      }
    }
    std::istringstream rng(to_text(section(s, "rng", path)));
    rng >> rng_;
    const auto& g = section(s, "torch_rng", path);
    torch::Tensor state = torch::empty({static_cast<long>(g.size())}, torch::kUInt8);
    std::copy(g.begin(), g.end(), state.data_ptr<std::uint8_t>());
    at::Generator generator = at::detail::getDefaultCPUGenerator();
    generator.set_state(state);
    const auto& r = section(s, "reservoir", path);
    if (r.size() != reservoir_count_ * px_ * sizeof(std::uint16_t)) {
      throw std::runtime_error(path + ": reservoir holds " + std::to_string(r.size()) +
                               " bytes, expected " + std::to_string(reservoir_count_) +
                               " frames of " + std::to_string(px_) + " pixels");
    }
    reservoir_.resize(reservoir_count_ * px_);
    std::memcpy(reservoir_.data(), r.data(), r.size());
    std::cerr << "learner: resumed from " << path << " at iteration " << iteration_ << " (policy v"
              << policy_version_ << ", level " << curriculum_.level() << ")\n";
  }

  void write_summary() const {
    FlatJson j;
    j.add("iterations", static_cast<double>(iteration_));
    j.add("env_steps", static_cast<double>(env_steps_));
    j.add("wall_s", wall_s());
    j.add("level", curriculum_.level());
    const OutcomeRates o = window_.rates();
    j.add("goal_reached_rate", o.goal_reached);
    j.add("timeout_rate", o.timeout);
    j.add("collision_rate", o.collision);
    j.add("out_of_bounds_rate", o.out_of_bounds);
    j.add("level_success_rate", curriculum_.success_rate());
    j.add("episodes", static_cast<double>(episodes_));
    j.add("dropped_chunks", static_cast<double>(gate_.dropped_total()));
    for (const auto& [level, at] : passed_) {
      j.add("level" + std::to_string(level) + "_passed_wall_s", at.first);
      j.add("level" + std::to_string(level) + "_passed_env_steps", at.second);
    }
    if (feed_) {
      j.add("log_weights_compared", static_cast<double>(log_compared_));
      j.add("log_weights_matched", static_cast<double>(log_matched_));
      j.add("log_first_divergence_iteration", static_cast<double>(log_first_divergence_));
    }
    j.write((dir_ / "summary.json").string());
  }

  Config cfg_;
  LearnerOptions opt_;
  fs::path dir_;
  std::unique_ptr<LogFeed> feed_;  // --from-log
  std::uint64_t log_compared_ = 0, log_matched_ = 0, log_first_divergence_ = 0;
  dds::Participant participant_;
  LearnerEndpoints io_;
  dds::ReaderWaitSet waitset_;  // declared after the readers it watches: destroyed first
  PpoTrainer ppo_;
  VaeTrainer vae_;
  ChunkGate gate_;
  EpisodeWindow window_;
  Curriculum curriculum_;
  std::mt19937_64 rng_;
  std::unique_ptr<MetricsLog> metrics_;
  std::map<std::uint32_t, ActorInfo> actors_;
  std::vector<msg::ExperienceChunk> pending_;
  std::map<std::uint64_t, std::pair<double, std::uint64_t>> return_by_encoder_;  // sum, count
  std::vector<msg::EpisodeEnd> held_episodes_;  // sync mode: applied at the update
  std::vector<msg::DepthFrame> held_frames_;
  std::uint64_t pending_steps_ = 0;
  double lag_sum_ = 0;
  Clock::time_point first_chunk_{};
  Clock::time_point last_progress_ = Clock::now();  // last accepted chunk or broadcast
  PpoBatch batch_;
  std::vector<float> vae_batches_;  // read by the VAE job: declared (destroyed) around it
  std::future<VaeLossValues> vae_job_;
  std::set<std::uint32_t> contributing_;  // actors whose chunks were accepted since they joined
  bool vae_round_pending_ = false;
  std::string curriculum_stop_;
  std::vector<std::uint16_t> reservoir_;
  std::size_t reservoir_count_ = 0, px_ = 0;
  std::uint64_t frames_seen_ = 0;
  std::uint16_t reservoir_range_mm_ = 10000;
  std::uint64_t iteration_ = 0, policy_version_ = 0, encoder_version_ = 0;
  std::uint64_t env_steps_ = 0, episodes_ = 0, vae_rounds_ = 0;
  std::uint64_t dropped_episodes_ = 0, dropped_depth_ = 0, incomplete_settles_ = 0;
  std::uint64_t control_seq_ = 0;
  std::uint32_t sent_sync_chunks_ = 0;
  std::map<int, std::pair<double, double>> passed_;  // level -> (wall_s, env_steps)
  double wall_offset_s_ = 0;
  Clock::time_point start_ = Clock::now();
  std::string stop_reason_ = "stopped";
};

}  // namespace

int run_learner(const Config& cfg, const LearnerOptions& options) {
  if (options.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(options.cpu, &set);
    if (sched_setaffinity(0, sizeof set, &set) != 0) {
      throw std::runtime_error("learner: cannot pin to core " + std::to_string(options.cpu));
    }
  }
  VaeTrainer::set_threads(cfg.learner.threads);
  std::unique_ptr<LogFeed> feed;
  Config c = cfg;
  if (!options.from_log.empty()) {
    if (options.resume)
      throw std::invalid_argument("learner: --from-log and --resume exclude each other");
    feed = std::make_unique<LogFeed>(options.from_log);
    if (feed->run_id() != c.run.run_id) {
      std::cerr << "learner: the log is of run '" << feed->run_id() << "'; training as that run\n";
      c.run.run_id = feed->run_id();
    }
    std::cerr << "learner: from log " << options.from_log << ": " << feed->chunks().size()
              << " chunks, " << feed->episodes().size() << " episode ends, "
              << feed->frames().size() << " depth frames\n";
  }
  // --record: a recorder thread with its own participant, started before the learner's
  // writers exist so it sees the first weights, and stopped after the last control.
  std::atomic<bool> stop_recording{false};
  std::thread recorder;
  if (!options.record.empty()) {
    log::RecordOptions ro;
    ro.output = options.record;
    recorder = std::thread([&c, ro, &stop_recording] {
      try {
        log::record(c, ro, &stop_recording);
      } catch (const std::exception& e) {
        std::cerr << "learner: recording stopped: " << e.what() << "\n";
      }
    });
  }
  struct JoinRecorder {
    std::thread& t;
    std::atomic<bool>& stop;
    ~JoinRecorder() {
      if (!t.joinable()) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(500));  // the tail, acknowledged
      stop = true;
      t.join();
    }
  } join{recorder, stop_recording};
  Learner learner(c, options, std::move(feed));
  return learner.run();
}

void register_learner_command(cli::CommandRegistry& registry) {
  auto o = std::make_shared<LearnerOptions>();
  CLI::App& cmd = registry.add(nullptr, "learner",
                               "run the learner: PPO, VAE fine-tuning, curriculum, checkpoints",
                               [o](const Config& cfg) { return run_learner(cfg, *o); });
  cmd.add_flag("--resume", o->resume, "continue from <run.run_dir>/checkpoints/latest.ckpt");
  cmd.add_option("--level", o->level, "start at this curriculum level")->check(CLI::Range(0, 7));
  cmd.add_option("--cpu", o->cpu, "pin the process to this core")->check(CLI::Range(0, 4095));
  cmd.add_option("--record", o->record,
                 "also record the run's topics to this experience log (as navrl record does)");
  cmd.add_option("--from-log", o->from_log,
                 "train on an experience log (navrl record) instead of actors, in recorded "
                 "order; compares the policy with the recorded weights");
}

}  // namespace navrl::learner
