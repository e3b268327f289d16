#pragma once
// A run's progress rules, decided after each update: when a curriculum level has passed
// (learner.promote_*; the time and env steps of each pass are kept for summary.json and
// checkpoints), when to promote, when to demote (learner.demote_threshold), and when the
// run stops (train.*: until_level, until_success, max_iterations, the max_minutes budget).
// The until-level stop needs the level to pass twice: once, then again over the next full
// window of fresh episodes, so one lucky window of a sliding check cannot end a run.
// DDS- and torch-free.

#include <cstdint>
#include <iosfwd>
#include <map>
#include <optional>
#include <string>

#include "config/config.h"
#include "learner/checkpoint.h"
#include "learner/episode_stats.h"

namespace navrl::learner {

class RunProgress {
 public:
  RunProgress(const TrainConfig& train, const LearnerConfig& learner, std::ostream& log)
      : train_(train), learner_(learner), log_(log) {}

  // After an update, before its weights go out, so the new level and the new policy reach
  // the actors together: records a level that passed, arms the until-level stop or
  // promotes. True if the level changed.
  bool after_update(Curriculum& curriculum, double wall_s, std::uint64_t env_steps);
  // Why the run ends after `iteration` updates, or "".
  std::string stop_reason(const Curriculum& curriculum, std::uint64_t iteration) const;
  // Why the time budget ends the run after `session_s` seconds of this process, or "".
  std::string budget_exhausted(double session_s) const;
  // Of the budget, after `session_s`; < 0 without a budget.
  double time_left_s(double session_s) const;

  const std::map<int, LevelPassed>& passed() const { return passed_; }
  std::uint64_t demotions() const { return demotions_; }
  void restore(std::map<int, LevelPassed> passed) { passed_ = std::move(passed); }

 private:
  TrainConfig train_;
  LearnerConfig learner_;
  std::ostream& log_;
  std::map<int, LevelPassed> passed_;
  std::string curriculum_stop_;
  // The until-level stop, armed by a first pass: Curriculum::episodes_added() then.
  std::optional<std::uint64_t> confirm_from_;
  int confirm_level_ = -1;
  std::uint64_t demotions_ = 0;
};

}  // namespace navrl::learner
