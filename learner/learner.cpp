// The learner loop (DESIGN.md §1), top to bottom as the data flows: take experience (DDS or
// a recorded log), assemble an iteration, update PPO, maybe fine-tune the VAE, move the
// curriculum, broadcast weights and control, record metrics, checkpoint. Each step's rules
// live in their own file; this one wires them:
//   iteration_assembler  the chunk gate, async/sync completeness, sync settlement
//   actor_registry       who is alive (heartbeats)
//   depth_reservoir      depth frames for fine-tuning (Algorithm R)
//   vae_finetune         the background fine-tuning round
//   run_progress         promotion and stop rules
//   checkpoint           the checkpoint file
//   iteration_report     metrics.csv, the status line, summary.json
//   learner_endpoints    DDS readers and the checked weight/control writes
//   log_feed             --from-log
#include "learner/learner.h"

#include <chrono>
#include <filesystem>
#include <iostream>
#include <random>
#include <sstream>

#include "config/config_io.h"
#include "learner/actor_registry.h"
#include "learner/checkpoint.h"
#include "learner/depth_reservoir.h"
#include "learner/episode_stats.h"
#include "learner/iteration_assembler.h"
#include "learner/iteration_report.h"
#include "learner/learner_endpoints.h"
#include "learner/log_feed.h"
#include "learner/metrics.h"
#include "learner/ppo.h"
#include "learner/run_progress.h"
#include "learner/vae_finetune.h"
#include "learner/vae_trainer.h"
#include "messages/episode_outcome.h"
#include "messages/experience_layout.h"
#include "util/duration.h"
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

// Bad samples are counted always and logged at first and then now and then, so a flood of
// them cannot flood the log.
bool worth_logging(std::uint64_t count) { return count <= 5 || count % 1000 == 0; }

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
        out_(io_, cfg.run.run_id),
        ppo_(cfg.ppo, static_cast<std::uint64_t>(cfg.run.seed)),
        vae_(cfg.sim.camera_height, cfg.sim.camera_width, finetune_config(cfg),
             static_cast<std::uint64_t>(cfg.run.seed) + 1, cfg.sim.camera_max_range_m),
        assembler_(cfg.run.run_id, cfg.ppo),
        actors_(cfg.learner.actor_timeout_s, std::cerr),
        reservoir_(static_cast<std::size_t>(cfg.learner.reservoir_frames),
                   static_cast<std::size_t>(cfg.sim.camera_width) * cfg.sim.camera_height),
        finetune_(vae_, cfg.learner),
        window_(static_cast<std::size_t>(cfg.learner.episode_window)),
        curriculum_(cfg.sim.level, cfg.learner.max_level, cfg.learner.promote_metric,
                    cfg.learner.promote_threshold,
                    static_cast<std::size_t>(cfg.learner.promote_window)),
        progress_(cfg.train, cfg.learner, std::cerr),
        rng_(static_cast<std::uint64_t>(cfg.run.seed) ^ 0x1EA7E5ULL) {
    for (dds::ReaderBase* r : std::initializer_list<dds::ReaderBase*>{
             &io_.experience, &io_.episode_end, &io_.status, &io_.depth}) {
      waitset_.add(*r);
    }
  }

  int run() {
    fs::create_directories(dir_ / "checkpoints");
    save_config(cfg_, (dir_ / "config.yaml").string());
    if (opt_.resume) {
      restore_checkpoint();
    } else {
      load_vae();
    }
    if (opt_.level >= 0) curriculum_.set_level(opt_.level);
    metrics_ = std::make_unique<MetricsLog>((dir_ / "metrics.csv").string(), metrics_columns(),
                                            opt_.resume ? static_cast<double>(iteration_) : -1);
    std::cerr << "learner: run '" << cfg_.run.run_id << "' in " << dir_.string() << ", "
              << participant_.description() << ", ppo " << cfg_.ppo.mode << ", "
              << cfg_.ppo.steps_per_iteration << " steps/iteration, level " << curriculum_.level()
              << (opt_.resume ? " (resumed)" : "") << "\n";
    adopt_running_actors();
    broadcast_encoder();
    broadcast_policy();
    broadcast_control(msg::RUN);
    start_ = Clock::now();
    if (vae_round_pending_) finetune_.start(reservoir_, rng_);  // due when the checkpoint was taken
    const int code = loop();
    if (feed_) {
      std::cerr << "learner: from log: the policy matched the recorded weights at "
                << feed_->matched() << " of " << feed_->compared() << " versions";
      if (feed_->malformed()) std::cerr << " (" << feed_->malformed() << " malformed samples)";
      std::cerr << "\n";
    }
    broadcast_control(msg::STOP);
    save_checkpoint();
    metrics_->plot((dir_ / "plots" / "training.png").string());
    write_summary((dir_ / "summary.json").string(), summary());
    io_.control.wait_for_acknowledgments(std::chrono::seconds(2));
    std::cout << "learner: " << stop_reason_ << " after " << iteration_ << " iterations, "
              << env_steps_ << " env steps, " << format_duration(wall_s()) << "; results in "
              << dir_.string() << " (metrics.csv, plots/training.png, summary.json, "
              << "checkpoints/latest.ckpt)" << std::endl;
    return code;
  }

 private:
  // --- 1. take experience ---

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
      const std::size_t alive_before = actors_.alive();
      if (feed_) {
        feed_->deliver(policy_version_, sync(), feed_sink());
        if (!iteration_full() && feed_->exhausted()) {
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
      if (actors_.alive() != alive_before && sync() && sync_chunks() != out_.sent_sync_chunks()) {
        broadcast_control(msg::RUN);  // the chunks per actor follow the actors alive
      }
      if (const std::string why = progress_.budget_exhausted(session_s()); !why.empty()) {
        stop_reason_ = why;
        return 0;
      }
      if (sync() && assembler_.empty() && since(last_progress_) > cfg_.learner.sync_timeout_s) {
        // Nothing for a whole timeout: a lost weights or control sample would leave the
        // actors waiting for ever; publishing them again is harmless.
        std::cerr << "learner: no experience for " << cfg_.learner.sync_timeout_s
                  << " s; publishing policy v" << policy_version_ << " and control again\n";
        broadcast_control(msg::RUN);
        broadcast_policy();
        last_progress_ = Clock::now();
      }
      const bool sync_timed_out = sync() && !assembler_.empty() &&
                                  since(assembler_.first_chunk()) > cfg_.learner.sync_timeout_s;
      if (sync_timed_out) {
        std::cerr << "learner: sync iteration " << iteration_ + 1 << " has " << assembler_.steps()
                  << "/" << cfg_.ppo.steps_per_iteration << " steps after "
                  << cfg_.learner.sync_timeout_s << " s; updating with what arrived\n";
      }
      if (!iteration_full() && !sync_timed_out) {
        // Only when experience stopped coming (a slow iteration is not a stall).
        const double wait = cfg_.learner.wait_log_s;
        if (since(last_wait_log) > wait && since(last_progress_) > wait) {
          std::cerr << "learner: no experience for " << format_duration(since(last_progress_))
                    << " (" << assembler_.steps() << "/" << cfg_.ppo.steps_per_iteration
                    << " steps, " << actors_.alive() << " actors alive, "
                    << assembler_.gate().dropped_total() << " chunks dropped)\n";
          last_wait_log = Clock::now();
        }
        continue;
      }
      last_wait_log = Clock::now();
      iterate(iteration_start, steps_at_start);
      if (feed_) feed_->compare(policy_version_, iteration_, ppo_.policy_blob());
      iteration_start = Clock::now();
      steps_at_start = env_steps_;
      if (const std::string why = progress_.stop_reason(curriculum_, iteration_); !why.empty()) {
        stop_reason_ = why;
        return 0;
      }
    }
  }

  void drain_status() {
    msg::ActorStatus s;
    while (io_.status.take(s)) {
      if (s.run_id() == cfg_.run.run_id) actors_.heartbeat(s, Clock::now());
    }
    actors_.expire(Clock::now());
  }

  void drain_episodes() {
    msg::EpisodeEnd e;
    while (io_.episode_end.take(e)) accept_episode(e);
  }

  void drain_depth() {
    msg::DepthFrame f;
    while (io_.depth.take(f)) accept_frame(f);
  }

  // Takes chunks until the iteration is full; the rest wait in the reader for the next one
  // (and face the version check again then).
  void drain_experience() {
    msg::ExperienceChunk c;
    while (assembler_.wants_more() && io_.experience.take(c)) accept_chunk(c);
  }

  LogFeed::Sink feed_sink() {
    return {[this](msg::EpisodeEnd& e) { accept_episode(e); },
            [this](msg::DepthFrame& f) { accept_frame(f); },
            [this](msg::ExperienceChunk& c) { accept_chunk(c); },
            [this] { return assembler_.wants_more(); }};
  }

  // --- admission: the same for DDS samples and logged ones ---

  // An episode end of another run, with an unknown outcome or inconsistent fields is
  // counted and dropped (never read as a success); sync mode holds it for the update.
  void accept_episode(msg::EpisodeEnd& e) {
    std::string why = e.run_id() != cfg_.run.run_id
                          ? "run '" + e.run_id() + "', expected '" + cfg_.run.run_id + "'"
                          : messages::check_episode_end(e);
    if (!why.empty()) {
      if (worth_logging(++dropped_episodes_)) {
        std::cerr << "learner: dropped an episode end of actor " << e.actor_id() << " (" << why
                  << "; " << dropped_episodes_ << " dropped so far)\n";
      }
    } else if (sync()) {
      assembler_.hold(std::move(e));
    } else {
      apply_episode(e);
    }
  }

  void accept_frame(msg::DepthFrame& f) {
    std::string why = messages::check_depth_frame(f);
    if (f.run_id() != cfg_.run.run_id) why = "run '" + f.run_id() + "'";
    if (f.width() != static_cast<std::uint32_t>(cfg_.sim.camera_width) ||
        f.height() != static_cast<std::uint32_t>(cfg_.sim.camera_height)) {
      why = std::to_string(f.width()) + "x" + std::to_string(f.height()) + " pixels";
    }
    if (!why.empty()) {
      if (worth_logging(++dropped_depth_)) {
        std::cerr << "learner: dropped a depth frame of actor " << f.actor_id() << " (" << why
                  << "; " << dropped_depth_ << " dropped so far)\n";
      }
    } else if (sync()) {
      assembler_.hold(std::move(f));
    } else {
      reservoir_.add(f.depth_mm().data(), f.max_range_mm(), rng_);
    }
  }

  void accept_chunk(msg::ExperienceChunk& c) {
    const std::uint32_t actor = c.actor_id();
    const std::string why = assembler_.add_chunk(c, policy_version_, encoder_version_);
    if (!why.empty()) {
      if (why != "stale_policy" && why != "stale_encoder") {
        std::cerr << "learner: dropped a chunk (" << why
                  << "): " << assembler_.gate().last_detail() << "\n";
      }
      return;
    }
    last_progress_ = Clock::now();
    actors_.contributed(actor);
  }

  void apply_episode(const msg::EpisodeEnd& e) {
    EpisodeRecord r;
    r.level = static_cast<int>(e.curriculum_level());
    r.outcome = *messages::from_message(e.outcome());  // checked by accept_episode
    r.goal_reached = e.goal_reached();
    r.episode_return = e.episode_return();
    r.length_steps = static_cast<int>(e.length_steps());
    r.final_goal_distance_m = e.final_goal_distance_m();
    window_.add(r);
    curriculum_.add(r);
    ++episodes_;
    return_by_encoder_.add(e.encoder_version(), r.episode_return);
  }

  // --- 2. assemble an iteration ---

  bool iteration_full() const {
    return assembler_.full(actors_.ids(), out_.sent_sync_chunks(), feed_ != nullptr);
  }

  // Sync: waits until every record the chunks announce has arrived, then applies them in
  // their settled order. Episode ends are reliable and kept; depth frames are samples
  // (KEEP_LAST) that a burst can overwrite, so the wait is short.
  void settle_sync_records() {
    const auto deadline = Clock::now() + std::chrono::seconds(2);
    while (!assembler_.records_complete() && !stop_requested()) {
      if (Clock::now() > deadline) {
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
    const IterationAssembler::Settled s = assembler_.settle();
    for (const msg::EpisodeEnd& e : s.episodes) apply_episode(e);
    for (const msg::DepthFrame& f : s.frames) {
      reservoir_.add(f.depth_mm().data(), f.max_range_mm(), rng_);
    }
  }

  void iterate(Clock::time_point iteration_start, std::uint64_t steps_at_start) {
    if (sync()) settle_sync_records();
    const IterationAssembler::Iteration it = assembler_.take();
    batch_.clear();
    for (const msg::ExperienceChunk& c : it.chunks) append_chunk(c, cfg_.ppo, batch_);
    env_steps_ += batch_.size();

    // --- 3. update ---
    const PpoStats stats = ppo_.update(batch_);
    ++iteration_;
    ++policy_version_;

    // --- 4. maybe fine-tune the VAE: async mode trains in the background while PPO goes
    // on (the round's CPU time would otherwise stall the learner and turn the actors'
    // chunks stale); sync mode waits for it, so the encoder changes at a reproducible
    // iteration.
    std::optional<VaeLossValues> vae = finish_vae_round(/*wait=*/false);
    const bool vae_due = finetune_.due(iteration_, reservoir_);
    if (vae_due && sync()) {
      finetune_.start(reservoir_, rng_);
      vae = finish_vae_round(/*wait=*/true);
    }

    // --- 5. curriculum, checkpoint, broadcast ---
    const bool promoted = progress_.after_update(curriculum_, wall_s(), env_steps_);
    // The checkpoint precedes an async round (saving never waits for one) and records that
    // the round is due, so a resumed run starts it first.
    if (cfg_.learner.checkpoint_every > 0 &&
        iteration_ % static_cast<std::uint64_t>(cfg_.learner.checkpoint_every) == 0) {
      save_checkpoint(/*vae_round_pending=*/vae_due && !sync());
    }
    if (vae_due && !sync()) finetune_.start(reservoir_, rng_);
    // Sync actors wait for a control naming the new policy version, so every chunk of it
    // runs at the level decided here.
    if (promoted || sync()) broadcast_control(msg::RUN);
    broadcast_policy();

    // --- 6. metrics ---
    IterationReport r = report();
    r.ppo = stats;
    r.batch_steps = batch_.size();
    r.chunks = it.chunks.size();
    r.iteration_s = since(iteration_start);
    r.env_steps_per_s =
        static_cast<double>(env_steps_ - steps_at_start) / std::max(r.iteration_s, 1e-9);
    r.mean_policy_lag = it.mean_policy_lag;
    r.vae = vae;
    metrics_->add(metrics_row(r));
    std::cerr << status_line(r) << "\n";
    if (iteration_ % 10 == 0) metrics_->plot((dir_ / "plots" / "training.png").string());
  }

  // If a round finished (or, with wait, once it has), publishes the new encoder.
  std::optional<VaeLossValues> finish_vae_round(bool wait) {
    std::optional<VaeLossValues> v = finetune_.finish(wait);
    if (!v) return v;
    // DESIGN.md §6: the round's effect on the policy, as the mean return of the episodes
    // flown with the encoder before the previous round and since it.
    std::cerr << "learner: VAE round " << finetune_.rounds() << " done: mean return with encoder v"
              << encoder_version_ - 1 << " " << return_by_encoder_.describe(encoder_version_ - 1)
              << ", with v" << encoder_version_ << " " << return_by_encoder_.describe(encoder_version_)
              << "; publishing v" << encoder_version_ + 1 << "\n";
    ++encoder_version_;
    broadcast_encoder();
    return v;
  }

  // --- broadcasting ---

  // A learner restarted while actors kept running must publish versions newer than what
  // the actors hold, or they would refuse its weights as stale.
  void adopt_running_actors() {
    const auto until =
        feed_ ? Clock::now()
              : Clock::now() + std::chrono::milliseconds(
                                   static_cast<int>(1.5 * cfg_.actor.heartbeat_ms));
    while (Clock::now() < until && !stop_requested()) {
      io_.status.wait_for_data(std::chrono::milliseconds(50));
      drain_status();
    }
    if (actors_.alive()) {
      std::cerr << "learner: " << actors_.alive() << " actor(s) already running (policy v"
                << actors_.max_policy_version() << ")\n";
    }
    policy_version_ = std::max(policy_version_, actors_.max_policy_version()) + 1;
    encoder_version_ = std::max(encoder_version_, actors_.max_encoder_version()) + 1;
  }

  void broadcast_policy() {
    out_.weights(msg::POLICY, policy_version_, PpoTrainer::architecture(), ppo_.policy_blob());
  }

  void broadcast_encoder() {
    out_.weights(msg::ENCODER, encoder_version_, vae_.encoder_architecture(), vae_.encoder_blob());
  }

  void broadcast_control(msg::ControlCommand command) {
    out_.control(command, {curriculum_.level(), sync_chunks(), policy_version_});
  }

  // Sync: chunks per actor and version so that the actors alive fill steps_per_iteration.
  std::uint32_t sync_chunks() const {
    if (!sync()) return 0;
    std::uint64_t envs = actors_.total_envs();
    if (envs == 0) envs = static_cast<std::uint64_t>(cfg_.actor.num_envs);
    const std::uint64_t per = envs * static_cast<std::uint64_t>(cfg_.ppo.horizon);
    return static_cast<std::uint32_t>(
        std::max<std::uint64_t>(1, (cfg_.ppo.steps_per_iteration + per - 1) / per));
  }

  // --- 7. checkpoints (DESIGN.md §9) ---

  fs::path checkpoint_path() const { return dir_ / "checkpoints" / "latest.ckpt"; }

  void save_checkpoint(bool vae_round_pending = false) {
    if (finish_vae_round(/*wait=*/true)) {  // the VAE must not change while it is saved
      std::cerr << "learner: checkpoint waited for a VAE round (encoder v" << encoder_version_
                << ")\n";
    }
    vae_round_pending_ = vae_round_pending;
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
    n.vae_round_pending = vae_round_pending_;
    n.level = curriculum_.level();
    n.wall_s = wall_s();
    n.passed = progress_.passed();
    c.ppo = ppo_.checkpoint();
    c.vae = vae_.checkpoint();
    std::ostringstream rng;
    rng << rng_;
    c.rng = rng.str();
    c.torch_rng = VaeTrainer::global_rng_state();
    c.reservoir = reservoir_.frame_bytes();
    c.episode_window = window_.serialize();
    c.curriculum = curriculum_.serialize();
    c.config_yaml = to_yaml(cfg_);
    write_checkpoint(checkpoint_path().string(), c);
  }

  void restore_checkpoint() {
    const std::string path = checkpoint_path().string();
    if (!fs::exists(path)) {
      throw std::runtime_error("learner --resume: no checkpoint '" + path +
                               "' (start without --resume, or point run.run_dir at the run)");
    }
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
    progress_.restore(n.passed);
    std::istringstream rng(c.rng);
    rng >> rng_;
    VaeTrainer::set_global_rng_state(c.torch_rng);
    std::cerr << "learner: resumed from " << path << " at iteration " << iteration_ << " (policy v"
              << policy_version_ << ", level " << curriculum_.level() << ")\n";
  }

  void load_vae() {
    const std::string path =
        cfg_.learner.vae.empty() ? reference_vae_path(cfg_) : cfg_.learner.vae;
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

  // --- reports ---

  // The state every report shares; iterate() adds the update's own numbers.
  IterationReport report() const {
    IterationReport r;
    r.iteration = iteration_;
    r.env_steps = env_steps_;
    r.episodes = episodes_;
    r.policy_version = policy_version_;
    r.encoder_version = encoder_version_;
    r.wall_s = wall_s();
    r.level = curriculum_.level();
    r.level_success_rate = curriculum_.success_rate();
    r.level_episodes = curriculum_.episodes_at_level();
    r.outcomes = window_.rates();
    r.actors_alive = actors_.alive();
    r.dropped_chunks = assembler_.gate().dropped();
    r.dropped_episode_ends = dropped_episodes_;
    r.dropped_depth_frames = dropped_depth_;
    r.depth_frames = reservoir_.size();
    r.vae_rounds = finetune_.rounds();
    r.time_left_s = progress_.time_left_s(session_s());
    return r;
  }

  RunSummary summary() const {
    RunSummary s;
    s.last = report();
    s.passed = progress_.passed();
    if (feed_) {
      s.from_log = true;
      s.log_compared = feed_->compared();
      s.log_matched = feed_->matched();
      s.log_first_divergence = feed_->first_divergence();
    }
    return s;
  }

  // --- small helpers ---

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

  bool sync() const { return cfg_.ppo.mode == "sync"; }
  static double since(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
  }
  double session_s() const { return since(start_); }  // this process' part of the run
  double wall_s() const { return wall_offset_s_ + session_s(); }

  Config cfg_;
  LearnerOptions opt_;
  fs::path dir_;
  std::unique_ptr<LogFeed> feed_;  // --from-log
  dds::Participant participant_;
  LearnerEndpoints io_;
  dds::ReaderWaitSet waitset_;  // declared after the readers it watches: destroyed first
  Broadcaster out_;
  PpoTrainer ppo_;
  VaeTrainer vae_;
  IterationAssembler assembler_;
  ActorRegistry actors_;
  DepthReservoir reservoir_;
  VaeFinetuneJob finetune_;  // uses vae_: declared after it, so destroyed (joined) first
  ReturnByEncoder return_by_encoder_;
  EpisodeWindow window_;
  Curriculum curriculum_;
  RunProgress progress_;
  std::mt19937_64 rng_;  // reservoir replacement and VAE batch draws, in that order
  std::unique_ptr<MetricsLog> metrics_;
  PpoBatch batch_;
  bool vae_round_pending_ = false;
  std::uint64_t iteration_ = 0, policy_version_ = 0, encoder_version_ = 0;
  std::uint64_t env_steps_ = 0, episodes_ = 0;
  std::uint64_t dropped_episodes_ = 0, dropped_depth_ = 0;
  double wall_offset_s_ = 0;  // run time before this process (resumed runs)
  Clock::time_point start_ = Clock::now();
  Clock::time_point last_progress_ = Clock::now();  // last accepted chunk or broadcast
  std::string stop_reason_ = "stopped";
};

}  // namespace

int run_learner_loop(const Config& cfg, const LearnerOptions& options,
                     std::unique_ptr<LogFeed> feed) {
  Learner learner(cfg, options, std::move(feed));
  return learner.run();
}

}  // namespace navrl::learner
