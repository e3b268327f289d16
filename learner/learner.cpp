// The learner loop (DESIGN.md §1), top to bottom as the data flows: take experience (DDS or
// a recorded log), assemble an iteration, update PPO, maybe fine-tune the VAE, move the
// curriculum, broadcast weights and control, record metrics, checkpoint. Each step's rules
// live in their own file; this one wires them:
//   experience_intake    input: DDS readers or the log (log_feed), the gates (experience),
//                        the iteration being assembled and the sync settlement
//                        (iteration_assembler), heartbeats (actor_registry)
//   training_state       PPO (ppo), VAE and its fine-tuning job (vae_finetune), depth
//                        reservoir (depth_reservoir), episode statistics (episode_stats),
//                        promotion and stop rules (run_progress), counters; the checkpoint
//                        file (checkpoint)
//   learner_endpoints    the DDS entities and the checked weight/control writes
//   iteration_report     metrics.csv (metrics), the status line, summary.json
#include "learner/learner.h"

#include <chrono>
#include <filesystem>
#include <iostream>
#include <thread>

#include "config/config_io.h"
#include "learner/experience_intake.h"
#include "learner/iteration_report.h"
#include "learner/learner_endpoints.h"
#include "learner/log_feed.h"
#include "learner/metrics.h"
#include "learner/training_state.h"
#include "learner/validation.h"
#include "nets/policy_inference.h"
#include "util/duration.h"
#include "util/paths.h"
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

class Learner {
 public:
  // With a log feed (--from-log) the learner trains on the log and publishes under its
  // own run id, so a recorded run that still goes on is left alone.
  Learner(const Config& cfg, const LearnerOptions& opt, std::unique_ptr<LogFeed> feed)
      : cfg_(cfg),
        opt_(opt),
        dir_(cfg.run.run_dir),
        feed_(std::move(feed)),
        participant_(participant_run(cfg, feed_.get()), cfg.dds, "learner"),
        io_(participant_),
        out_(io_, cfg.run.run_id),
        others_(io_, out_, std::cerr),
        state_(cfg_),
        intake_(cfg_, io_, feed_.get(), state_),
        validator_(cfg_, dir_) {}

  int run() {
    fs::create_directories(dir_ / "checkpoints");
    save_config(cfg_, (dir_ / "config.yaml").string());
    if (opt_.resume) {
      resume();
      validator_.restore(state_.best_validation(), state_.best_validation_iteration());
    } else if (!cfg_.learner.init_from.empty()) {
      state_.init_from(cfg_.learner.init_from);
    } else {
      state_.load_vae();
    }
    if (opt_.level >= 0) state_.set_level(opt_.level);
    metrics_ =
        std::make_unique<MetricsLog>((dir_ / "metrics.csv").string(), metrics_columns(),
                                     opt_.resume ? static_cast<double>(state_.iteration()) : -1);
    std::cerr << "learner: run '" << cfg_.run.run_id << "' in " << dir_.string() << ", "
              << participant_.description() << ", ppo " << cfg_.ppo.mode << ", "
              << cfg_.ppo.steps_per_iteration << " steps/iteration, level " << state_.level()
              << (opt_.resume ? " (resumed)" : "") << "\n";
    adopt_running_actors();
    broadcast_encoder();
    broadcast_policy();
    broadcast_control(msg::RUN);
    start_ = Clock::now();
    if (state_.vae_round_pending()) state_.start_vae_round();  // due at the checkpoint
    const int code = loop();
    if (feed_) {
      std::cerr << "learner: from log: the policy matched the recorded weights at "
                << feed_->matched() << " of " << feed_->compared() << " versions";
      if (feed_->malformed()) std::cerr << " (" << feed_->malformed() << " malformed samples)";
      std::cerr << "\n";
    }
    // Before the STOP: `navrl train` tells a finished run from actors that stopped on their
    // own by this line.
    std::cerr << "learner: " << stop_reason_ << "; " << kStoppingActors << "\n";
    broadcast_control(msg::STOP);
    finish_validation();
    save_checkpoint();
    metrics_->plot((dir_ / "plots" / "training.png").string());
    write_summary((dir_ / "summary.json").string(), summary());
    see_the_actors_stop();
    std::cout << "learner: " << stop_reason_ << " after " << state_.iteration() << " iterations, "
              << state_.env_steps() << " env steps, " << format_duration(wall_s())
              << "; results in " << dir_.string() << " (metrics.csv, plots/training.png, "
              << "summary.json, checkpoints/latest.ckpt)" << std::endl;
    return code;
  }

 private:
  // --- 1. take experience ---

  // Returns the exit code.
  int loop() {
    auto last_wait_log = Clock::now();
    auto iteration_start = Clock::now();
    std::uint64_t steps_at_start = state_.env_steps();
    while (true) {
      if (stop_requested()) {
        stop_reason_ = "stopped by signal";
        return 0;
      }
      const std::size_t alive_before = intake_.actors().alive();
      intake_.poll();
      others_.poll();
      if (intake_.exhausted()) {
        stop_reason_ = "experience log exhausted";
        return 0;
      }
      if (const std::string gap = intake_.log_gap(); !gap.empty()) {
        std::cerr << "learner: " << gap << "\n";
        stop_reason_ = "stopped at a gap in the experience log";
        return 1;
      }
      if (intake_.actors().alive() != alive_before && sync() &&
          sync_chunks() != out_.sent_sync_chunks()) {
        broadcast_control(msg::RUN);  // the chunks per actor follow the actors alive
      }
      if (const std::string why = state_.progress().budget_exhausted(session_s()); !why.empty()) {
        stop_reason_ = why;
        return 0;
      }
      if (sync() && intake_.assembler().empty() &&
          since(intake_.last_progress()) > cfg_.learner.sync_timeout_s) {
        // Nothing for a whole timeout: a lost weights or control sample would leave the
        // actors waiting for ever; publishing them again is harmless.
        std::cerr << "learner: no experience for " << cfg_.learner.sync_timeout_s
                  << " s; publishing policy v" << state_.policy_version() << " and control again\n";
        broadcast_control(msg::RUN);
        broadcast_policy();
        intake_.mark_progress();
      }
      const IterationAssembler& pending = intake_.assembler();
      const bool sync_timed_out =
          sync() && !pending.empty() && since(pending.first_chunk()) > cfg_.learner.sync_timeout_s;
      if (sync_timed_out) {
        std::cerr << "learner: sync iteration " << state_.iteration() + 1 << " has "
                  << pending.steps() << "/" << cfg_.ppo.steps_per_iteration << " steps after "
                  << cfg_.learner.sync_timeout_s << " s; updating with what arrived\n";
      }
      if (!iteration_full() && !sync_timed_out) {
        // Only when experience stopped coming (a slow iteration is not a stall).
        const double wait = cfg_.learner.wait_log_s;
        const double idle = since(intake_.last_progress());
        if (since(last_wait_log) > wait && idle > wait) {
          std::cerr << "learner: no experience for " << format_duration(idle) << " ("
                    << pending.steps() << "/" << cfg_.ppo.steps_per_iteration << " steps, "
                    << intake_.actors().alive() << " actors alive, "
                    << pending.gate().dropped_total() << " chunks dropped)\n";
          const std::vector<std::uint32_t> unheard = intake_.actors().writing_unheard();
          if (!unheard.empty() && pending.gate().dropped_total() == 0) {
            std::cerr << "learner: " << unheard.size() << " actor(s) (first: " << unheard[0]
                      << ") report chunks sent, but none arrived: an actor of another navrl "
                         "version writes an experience type this learner does not read "
                         "(idl/README.md), or its writes do not reach this host\n";
          }
          last_wait_log = Clock::now();
        }
        continue;
      }
      last_wait_log = Clock::now();
      iterate(iteration_start, steps_at_start);
      if (feed_) feed_->compare(state_.policy_version(), state_.iteration(), state_.policy_blob());
      iteration_start = Clock::now();
      steps_at_start = state_.env_steps();
      if (const std::string why = state_.stop_reason(); !why.empty()) {
        stop_reason_ = why;
        return 0;
      }
    }
  }

  // --- 2. assemble an iteration ---

  bool iteration_full() const { return intake_.full(out_.sent_sync_chunks()); }

  void iterate(Clock::time_point iteration_start, std::uint64_t steps_at_start) {
    if (sync()) intake_.settle();
    const IterationAssembler::Iteration it = intake_.take();
    batch_.clear();
    for (const msg::ExperienceChunkV2& c : it.chunks) append_chunk(c, cfg_.ppo, batch_);

    // --- 3. update ---
    std::uint64_t encoder = 0;
    for (const msg::ExperienceChunkV2& c : it.chunks)
      encoder = std::max(encoder, c.encoder_version());
    const PpoStats stats = state_.update(batch_, encoder);

    // --- 4. maybe fine-tune the VAE: async mode trains in the background while PPO goes
    // on (the round's CPU time would otherwise stall the learner and turn the actors'
    // chunks stale); sync mode waits for it, so the encoder changes at a reproducible
    // iteration.
    std::optional<VaeLossValues> vae = finish_vae_round(/*wait=*/false);
    const bool vae_due = state_.vae_round_due();
    if (vae_due && sync()) {
      state_.start_vae_round();
      vae = finish_vae_round(/*wait=*/true);
    }

    // --- 5. curriculum and this iteration's metrics row ---
    const bool promoted = state_.update_curriculum(wall_s());
    // Polled here, so a round that has just finished does not make the next one skip and
    // its best policy goes into this iteration's checkpoint.
    const std::optional<ValidationResult> validation = take_validation();
    // The row is written before the checkpoint: a learner killed between the two resumes
    // from the older checkpoint and drops the newer rows (MetricsLog's keep_up_to), where
    // the other order lost the checkpoint iteration's row (MultiHost.LearnerKilledAnd-
    // ResumedActorsStay failed 1 run in 10). iteration_s therefore leaves out the
    // checkpoint and the broadcast below.
    IterationReport r = report();
    r.ppo = stats;
    r.batch_steps = batch_.size();
    r.chunks = it.chunks.size();
    r.iteration_s = since(iteration_start);
    r.env_steps_per_s =
        static_cast<double>(state_.env_steps() - steps_at_start) / std::max(r.iteration_s, 1e-9);
    r.mean_policy_lag = it.mean_policy_lag;
    r.vae = vae;
    r.validation = validation;
    metrics_->add(metrics_row(r));
    std::cerr << status_line(r) << "\n";
    if (state_.iteration() % 10 == 0) metrics_->plot((dir_ / "plots" / "training.png").string());

    // --- 6. checkpoint, broadcast ---
    // The checkpoint precedes an async round (saving never waits for one) and records that
    // the round is due, so a resumed run starts it first.
    if (cfg_.learner.checkpoint_every > 0 &&
        state_.iteration() % static_cast<std::uint64_t>(cfg_.learner.checkpoint_every) == 0) {
      save_checkpoint(/*vae_round_pending=*/vae_due && !sync());
    }
    if (vae_due && !sync()) state_.start_vae_round();
    // Sync actors wait for a control naming the new policy version, so every chunk of it
    // runs at the level decided here.
    if (promoted || sync()) broadcast_control(msg::RUN);
    broadcast_policy();
    // --- validation, in a child process, of the new policy if a round is due.
    if (!feed_ && validator_.due(state_.iteration())) {
      validator_.start(state_.iteration(), state_.policy_file(wall_s()));
    }
  }

  // A finished VAE round (or, with wait, once it has) is a new encoder: published at once.
  std::optional<VaeLossValues> finish_vae_round(bool wait) {
    std::optional<VaeLossValues> v = state_.finish_vae_round(wait);
    if (v) broadcast_encoder();
    return v;
  }

  // --- broadcasting ---

  // A learner restarted while actors kept running must publish versions newer than what
  // the actors hold, or they would refuse its weights as stale.
  void adopt_running_actors() {
    if (!feed_) {
      intake_.poll_heartbeats(
          std::chrono::milliseconds(static_cast<int>(1.5 * cfg_.actor.heartbeat_ms)));
    }
    const ActorRegistry& actors = intake_.actors();
    if (actors.alive()) {
      std::cerr << "learner: " << actors.alive() << " actor(s) already running (policy v"
                << actors.max_policy_version() << ")\n";
    }
    state_.adopt_versions(actors.max_policy_version(), actors.max_encoder_version());
  }

  // A run that ends on its budget or its level takes in the validation round still running
  // (on the cores the stopped actors leave), so its last policy is not lost to best.ckpt;
  // a signal ends the wait (and the round).
  // Its score goes into metrics.csv as a row of its own (validation_row).
  void finish_validation() {
    if (!validator_.running() || stop_requested()) return;
    std::cerr << "learner: waiting for the validation round of iteration "
              << validator_.running_iteration() << " to finish (a signal ends it)\n";
    while (validator_.running() && !stop_requested()) {
      if (std::optional<ValidationResult> validation = take_validation()) {
        IterationReport r = report();
        r.validation = std::move(validation);
        metrics_->add(validation_row(r));
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
  }

  // A finished validation round's result (once), its best score kept in the training state
  // (and so in the next checkpoint).
  std::optional<ValidationResult> take_validation() {
    std::optional<ValidationResult> validation = validator_.poll();
    if (validation)
      state_.set_best_validation(validator_.best_score(), validator_.best_iteration());
    return validation;
  }

  // Waits (at most 10 s) for every actor alive to say STOPPING, repeating the STOP each
  // second; an actor that never does is named (`navrl train` ends it after its grace).
  void see_the_actors_stop() {
    const std::size_t left =
        intake_.await_stops(std::chrono::seconds(10), [this] { broadcast_control(msg::STOP); });
    if (left > 0) {
      std::cerr << "learner: " << left << " actor(s) did not confirm the STOP within 10 s:";
      for (const std::uint32_t id : intake_.actors().ids()) std::cerr << " " << id;
      std::cerr << "\n";
    }
    io_.control.wait_for_acknowledgments(std::chrono::seconds(2));
  }

  void broadcast_policy() {
    out_.weights(msg::POLICY, state_.policy_version(),
                 nets::policy_architecture(cfg_.policy.hidden_units()), state_.policy_blob());
  }

  void broadcast_encoder() {
    state_.record_published_encoder();
    out_.weights(msg::ENCODER, state_.encoder_version(), state_.encoder_architecture(),
                 state_.encoder_blob());
  }

  void broadcast_control(msg::ControlCommand command) {
    out_.control(command, {state_.level(), sync_chunks(), state_.policy_version(),
                           static_cast<float>(cfg_.learner.review_fraction)});
  }

  std::uint32_t sync_chunks() const {
    return sync() ? intake_.actors().chunks_per_actor(cfg_.ppo.steps_per_iteration,
                                                      cfg_.ppo.horizon, cfg_.actor.num_envs)
                  : 0;
  }

  // --- 7. checkpoints (DESIGN.md §9) ---

  std::string checkpoint_path() const { return (dir_ / "checkpoints" / "latest.ckpt").string(); }

  void save_checkpoint(bool vae_round_pending = false) {
    if (finish_vae_round(/*wait=*/true)) {  // the VAE must not change while it is saved
      std::cerr << "learner: checkpoint waited for a VAE round (encoder v"
                << state_.encoder_version() << ")\n";
    }
    state_.save(checkpoint_path(), wall_s(), vae_round_pending);
  }

  void resume() {
    if (!fs::exists(checkpoint_path())) {
      throw std::runtime_error("learner --resume: no checkpoint '" + checkpoint_path() +
                               "' (start without --resume, or point run.run_dir at the run)");
    }
    state_.restore(checkpoint_path());
    std::cerr << "learner: resumed from " << checkpoint_path() << " at iteration "
              << state_.iteration() << " (policy v" << state_.policy_version() << ", level "
              << state_.level() << ")\n";
  }

  // --- reports ---

  // The state every report shares; iterate() adds the update's own numbers.
  IterationReport report() const {
    IterationReport r;
    state_.fill(r);
    r.wall_s = wall_s();
    r.actors_alive = intake_.actors().alive();
    r.other_learners = others_.count();
    r.dropped_chunks = intake_.assembler().gate().dropped();
    r.dropped_episode_ends = intake_.records().dropped_episode_ends();
    r.dropped_depth_frames = intake_.records().dropped_depth_frames();
    r.time_left_s = state_.progress().time_left_s(session_s());
    return r;
  }

  RunSummary summary() const {
    RunSummary s;
    s.last = report();
    s.passed = state_.progress().passed();
    s.best_validation = state_.best_validation();
    s.best_validation_iteration = state_.best_validation_iteration();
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

  bool sync() const { return cfg_.ppo.mode == "sync"; }
  static double since(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
  }
  double session_s() const { return since(start_); }  // this process' part of the run
  double wall_s() const { return state_.wall_offset_s() + session_s(); }

  Config cfg_;
  LearnerOptions opt_;
  fs::path dir_;
  std::unique_ptr<LogFeed> feed_;  // --from-log
  dds::Participant participant_;
  LearnerEndpoints io_;
  Broadcaster out_;
  OtherLearnerWatch others_;
  TrainingState state_;
  ExperienceIntake intake_;  // watches io_'s readers and feeds state_: destroyed first
  Validator validator_;
  std::unique_ptr<MetricsLog> metrics_;
  PpoBatch batch_;
  Clock::time_point start_ = Clock::now();
  std::string stop_reason_ = "stopped";
};

}  // namespace

int run_learner_loop(const Config& cfg, const LearnerOptions& options,
                     std::unique_ptr<LogFeed> feed) {
  Learner learner(cfg, options, std::move(feed));
  return learner.run();
}

}  // namespace navrl::learner
