#pragma once
// How an episode ended: the one outcome type of navrl's C++ code (simulator, actors,
// evaluator, learner). The EpisodeEnd message has its own wire enum; the only conversion
// between the two is common/messages/episode_outcome.h.

#include <cstdint>

namespace navrl::sim {

enum class Outcome : std::uint8_t {
  kNone,         // still flying
  kTimeout,      // reached the step limit: a truncation (the thesis' "success")
  kCollision,    // contact or d_obst < d_collision: terminated
  kOutOfBounds,  // left the height bounds or the enclosure: terminated
};

// The stricter success (DESIGN.md §5): the episode ran to its time limit and ended within
// this distance of the goal.
inline constexpr double kGoalReachedRadius_m = 1.0;

inline bool goal_reached(Outcome outcome, double final_goal_distance_m) {
  return outcome == Outcome::kTimeout && final_goal_distance_m <= kGoalReachedRadius_m;
}

}  // namespace navrl::sim
