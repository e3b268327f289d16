#include "learner/run_progress.h"

#include <algorithm>
#include <iomanip>
#include <ostream>

#include "util/duration.h"

namespace navrl::learner {

bool RunProgress::after_update(Curriculum& curriculum, double wall_s, std::uint64_t env_steps) {
  if (confirm_from_ && curriculum.level() != confirm_level_) confirm_from_.reset();
  const bool confirming =
      confirm_from_ && curriculum.episodes_added() - *confirm_from_ >= curriculum.window();
  if (confirming && !curriculum.passed()) {
    log_ << "learner: level " << confirm_level_ << " not confirmed: " << learner_.promote_metric
         << " rate " << std::fixed << std::setprecision(3) << curriculum.success_rate()
         << " over the next " << curriculum.window() << " episodes; training on\n";
    confirm_from_.reset();
  }
  if (curriculum.failing(learner_.demote_threshold)) {
    // Aerial Gym's rule (up above 0.7, down below 0.6): a level the policy keeps failing is
    // left for the one below until that passes again.
    const double rate = curriculum.success_rate();
    const int from = curriculum.level();
    if (!curriculum.demote()) return false;
    ++demotions_;
    log_ << "learner: demoted from level " << from << " to " << curriculum.level() << " ("
         << learner_.promote_metric << " rate " << std::fixed << std::setprecision(3) << rate
         << " < learner.demote_threshold " << learner_.demote_threshold << ")\n";
    return true;
  }
  if (!curriculum.passed()) return false;
  const int level = curriculum.level();
  if (passed_.try_emplace(level, LevelPassed{wall_s, static_cast<double>(env_steps)}).second) {
    log_ << "learner: level " << level << " passed (" << learner_.promote_metric << " rate "
         << std::fixed << std::setprecision(3) << curriculum.success_rate() << " over "
         << curriculum.episodes_at_level() << " episodes) after " << format_duration(wall_s) << ", "
         << env_steps << " env steps\n";
  }
  if (train_.until_level >= 0 && level >= train_.until_level) {
    if (!confirm_from_) {
      confirm_from_ = curriculum.episodes_added();
      confirm_level_ = level;
      log_ << "learner: level " << level << " passed; train.until_level stops the run if it "
           << "passes again over the next " << curriculum.window() << " episodes\n";
    } else if (confirming) {
      curriculum_stop_ = "level " + std::to_string(level) +
                         " passed its promotion threshold over two disjoint windows";
    }
    return false;
  }
  if (!curriculum.promote()) return false;  // at the top level: keep training there
  log_ << "learner: promoted to level " << curriculum.level() << "\n";
  return true;
}

std::string RunProgress::stop_reason(const Curriculum& curriculum, std::uint64_t iteration) const {
  if (!curriculum_stop_.empty()) return curriculum_stop_;
  if (train_.max_iterations > 0 && iteration >= static_cast<std::uint64_t>(train_.max_iterations)) {
    return "reached train.max_iterations = " + std::to_string(train_.max_iterations);
  }
  if (train_.until_success > 0 &&
      curriculum.episodes_at_level() >= static_cast<std::size_t>(learner_.promote_window) &&
      curriculum.success_rate() >= train_.until_success) {
    return "success rate " + std::to_string(curriculum.success_rate()) + " at level " +
           std::to_string(curriculum.level()) + " reached train.until_success";
  }
  return "";
}

std::string RunProgress::budget_exhausted(double session_s) const {
  if (train_.max_minutes > 0 && session_s >= train_.max_minutes * 60) {
    return "time budget of " + format_duration(train_.max_minutes * 60) + " used";
  }
  return "";
}

double RunProgress::time_left_s(double session_s) const {
  if (train_.max_minutes <= 0) return -1;
  return std::max(0.0, train_.max_minutes * 60 - session_s);
}

}  // namespace navrl::learner
