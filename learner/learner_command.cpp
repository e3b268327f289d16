#include "learner/learner_command.h"

#include <atomic>
#include <iostream>
#include <thread>

#include "cli/app.h"
#include "config/config_io.h"
#include "config/resume.h"
#include "learner/log_feed.h"
#include "learner/vae_trainer.h"
#include "log/recorder.h"
#include "nets/policy_file.h"
#include "util/cpu_affinity.h"
#include "util/sections.h"

namespace navrl::learner {

namespace {

// --record: a recorder thread with its own participant, started before the learner's
// writers exist so it sees the first weights, and stopped after the last control.
class RecorderThread {
 public:
  RecorderThread(const Config& cfg, const std::string& path) {
    if (path.empty()) return;
    log::RecordOptions ro;
    ro.output = path;
    thread_ = std::thread([cfg, ro, this] {
      try {
        log::record(cfg, ro, &stop_);
      } catch (const std::exception& e) {
        std::cerr << "learner: recording stopped: " << e.what() << "\n";
      }
    });
  }
  ~RecorderThread() {
    if (!thread_.joinable()) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(500));  // the tail, acknowledged
    stop_ = true;
    thread_.join();
  }
  RecorderThread(const RecorderThread&) = delete;
  RecorderThread& operator=(const RecorderThread&) = delete;

 private:
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace

int run_learner(const Config& cfg, const LearnerOptions& options) {
  if (options.cpu >= 0) pin_to_core(options.cpu, "learner --cpu");
  VaeTrainer::set_threads(cfg.learner.threads);
  std::unique_ptr<LogFeed> feed;
  // A learner resumed by hand (e.g. on its own host) keeps the run's settings as train does;
  // under `navrl train` its config is already merged and this changes nothing.
  Config c = options.resume ? resume_run_config(cfg, "learner", std::cerr) : cfg;
  if (!options.from_log.empty()) {
    if (options.resume) {
      throw std::invalid_argument("learner: --from-log and --resume exclude each other");
    }
    feed = std::make_unique<LogFeed>(options.from_log);
    if (feed->run_id() != c.run.run_id) {
      std::cerr << "learner: the log is of run '" << feed->run_id() << "'; training as that run\n";
      c.run.run_id = feed->run_id();
    }
    std::cerr << "learner: from log " << options.from_log << ": " << feed->chunks() << " chunks, "
              << feed->episodes() << " episode ends, " << feed->frames() << " depth frames\n";
  }
  const RecorderThread recorder(c, options.record);
  return run_learner_loop(c, options, std::move(feed));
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

void register_policy_file_command(cli::CommandRegistry& registry) {
  struct Options {
    std::string input, output;
    std::vector<std::string> edits;  // KEY=VALUE of the file's run configuration
  };
  auto o = std::make_shared<Options>();
  CLI::App& cmd = registry.add(
      nullptr, "policy-file",
      "a checkpoint's policy file: the policy with its PPO trainer state, the VAE it was "
      "trained with, config and counters, without the depth reservoir (what deploy/models/ "
      "commits; navrl eval --checkpoint and train --init-from read it)",
      [o](const Config&) {
        nets::PolicyFile p = nets::read_policy_file(o->input);
        if (!o->edits.empty()) {
          // The run's configuration with the edits, checked as any configuration is.
          Config run;
          config::Fields fields;
          run.describe(fields);
          config::apply_yaml_text(p.config_yaml, o->input + " (config)", fields);
          for (const std::string& e : o->edits) config::apply_override(e, fields);
          run.validate();
          p.config_yaml = to_yaml(run);
        }
        write_file_atomic(o->output, nets::encode_policy_file(p));
        std::cerr << "policy-file: " << o->output << " from " << o->input << " (iteration "
                  << p.counters["iteration"] << ", level " << p.counters["level"] << ", "
                  << p.counters["env_steps"] << " env steps"
                  << (p.trainer.empty() ? "; no trainer state: eval only" : "") << ")\n";
        return 0;
      });
  cmd.add_option("checkpoint", o->input, "a learner checkpoint or policy file")
      ->required()
      ->check(CLI::ExistingFile);
  cmd.add_option("-o,--output", o->output, "the policy file to write")->required();
  cmd.add_option("--edit", o->edits,
                 "KEY=VALUE: change a key of the run configuration the file carries, e.g. "
                 "policy.symmetric=true (how eval and export fly it); repeatable");
}

}  // namespace navrl::learner
