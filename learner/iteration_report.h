#pragma once
// What the learner reports: one metrics.csv row and one status line per iteration, and
// summary.json at the end of a run. The numbers are gathered by the learner loop into the
// plain structs below; this file only names, orders and formats them.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "learner/checkpoint.h"
#include "learner/episode_stats.h"
#include "learner/ppo.h"
#include "learner/vae_trainer.h"
#include "learner/validation.h"

namespace navrl::learner {

struct IterationReport {
  std::uint64_t iteration = 0, env_steps = 0, episodes = 0;
  std::uint64_t policy_version = 0, encoder_version = 0;
  double wall_s = 0;
  int level = 0;
  double level_success_rate = 0;  // the promotion metric over the level's window
  std::size_t level_episodes = 0;
  OutcomeRates outcomes;  // over the last learner.episode_window episodes
  PpoStats ppo;
  std::size_t batch_steps = 0, chunks = 0;
  double env_steps_per_s = 0, iteration_s = 0;
  std::size_t actors_alive = 0;
  std::size_t other_learners = 0;  // other learners seen publishing on this run id
  std::map<std::string, std::uint64_t> dropped_chunks;  // by gate reason, since the start
  std::uint64_t dropped_episode_ends = 0, dropped_depth_frames = 0;
  double mean_policy_lag = 0;
  std::size_t depth_frames = 0;                // in the reservoir
  std::optional<VaeLossValues> vae;            // a fine-tuning round finished in this iteration
  std::optional<ValidationResult> validation;  // a validation round finished
  std::uint64_t vae_rounds = 0;
  std::uint64_t demotions = 0;  // curriculum demotions so far (learner.demote_threshold)
  double time_left_s = -1;      // of the train.max_minutes budget; < 0 without one
};

// The metrics.csv columns, in order.
const std::vector<std::string>& metrics_columns();
// The row for metrics.csv (vae_loss and vae_anchor only after a fine-tuning round, val_*
// only in the iteration a validation round finished; val_iteration is the iteration of the
// policy it flew). Every key is one of metrics_columns().
std::map<std::string, double> metrics_row(const IterationReport& r);
// The row of a validation round taken in after the last iteration (the round a run waits
// for at its end): the counters (iteration, wall_s, env_steps, level, versions) and the
// val_* columns only, so it repeats no iteration's losses or rates.
std::map<std::string, double> validation_row(const IterationReport& r);
// "it 12 | 25k steps 3400/s | level 1 success 93.0% (300 ep) | goal ... | left 14m".
std::string status_line(const IterationReport& r);

struct RunSummary {
  IterationReport last;  // the state at the end of the run
  std::map<int, LevelPassed> passed;
  double best_validation = -1;  // score of checkpoints/best.ckpt (-1: none)
  std::uint64_t best_validation_iteration = 0;
  bool from_log = false;
  std::uint64_t log_compared = 0, log_matched = 0, log_first_divergence = 0;
};
// Writes summary.json; throws std::runtime_error if it cannot.
void write_summary(const std::string& path, const RunSummary& s);

}  // namespace navrl::learner
