#pragma once
// Episode-end bookkeeping of the learner: outcome rates over the last N episodes (thesis
// figures 7.1-7.7) and the curriculum's promotion rule (success rate over the last N
// episodes at the current level passes a threshold). Torch- and DDS-free.

#include <cstdint>
#include <deque>
#include <string>

#include "sim/outcome.h"

namespace navrl::learner {

struct EpisodeRecord {
  int level = 0;
  sim::Outcome outcome = sim::Outcome::kNone;
  bool goal_reached = false;  // timeout within sim::kGoalReachedRadius_m (DESIGN.md §5)
  double episode_return = 0;
  int length_steps = 0;
  double final_goal_distance_m = 0;
};

struct OutcomeRates {
  std::size_t episodes = 0;
  double timeout = 0, collision = 0, out_of_bounds = 0, goal_reached = 0;
  double mean_return = 0, mean_length = 0, mean_final_distance = 0;
};

class EpisodeWindow {
 public:
  explicit EpisodeWindow(std::size_t capacity) : capacity_(capacity) {}
  void add(const EpisodeRecord& r);
  void clear() { records_.clear(); }
  std::size_t size() const { return records_.size(); }
  bool full() const { return records_.size() >= capacity_; }
  std::size_t capacity() const { return capacity_; }
  OutcomeRates rates() const;
  // Text round trip of the records (checkpoints); restore throws std::runtime_error.
  std::string serialize() const;
  void restore(const std::string& text);

 private:
  std::size_t capacity_;
  std::deque<EpisodeRecord> records_;
};

class Curriculum {
 public:
  // metric: "goal_reached" or "timeout" (the thesis' success).
  Curriculum(int level, int max_level, std::string metric, double threshold, std::size_t window);

  // Episodes of other levels (still in flight after a promotion) are ignored.
  void add(const EpisodeRecord& r);
  int level() const { return level_; }
  // The promotion metric over the window at this level (0 while empty).
  double success_rate() const;
  std::size_t episodes_at_level() const { return window_.size(); }
  std::size_t window() const { return window_.capacity(); }
  // Episodes of this level added since the level was set (not kept in checkpoints).
  std::uint64_t episodes_added() const { return added_; }
  // True once the window is full and the success rate reaches the threshold.
  bool passed() const;
  // Moves to the next level (if below max_level) and starts a new window; false at the top.
  bool promote();
  // True once the window is full and the success rate is below `threshold` (> 0).
  bool failing(double threshold) const;
  // Moves to the level below (if above 0) and starts a new window; false at level 0.
  bool demote();
  void set_level(int level);
  std::string serialize() const;  // level and window
  void restore(const std::string& text);

 private:
  int level_, max_level_;
  std::string metric_;
  double threshold_;
  EpisodeWindow window_;
  std::uint64_t added_ = 0;
};

}  // namespace navrl::learner
