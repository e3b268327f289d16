#include "messages/episode_outcome.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace navrl::messages {

msg::EpisodeOutcome to_message(sim::Outcome outcome) {
  switch (outcome) {
    case sim::Outcome::kTimeout:
      return msg::TIMEOUT;
    case sim::Outcome::kCollision:
      return msg::COLLISION;
    case sim::Outcome::kOutOfBounds:
      return msg::OUT_OF_BOUNDS;
    case sim::Outcome::kNone:
      break;
  }
  throw std::invalid_argument("episode outcome: an episode still running has no EpisodeEnd");
}

std::optional<sim::Outcome> from_message(msg::EpisodeOutcome outcome) {
  // The enum arrives as a 32-bit integer: any value can come off the wire.
  switch (static_cast<std::uint32_t>(outcome)) {
    case msg::TIMEOUT:
      return sim::Outcome::kTimeout;
    case msg::COLLISION:
      return sim::Outcome::kCollision;
    case msg::OUT_OF_BOUNDS:
      return sim::Outcome::kOutOfBounds;
    default:
      return std::nullopt;
  }
}

std::string check_episode_end(const msg::EpisodeEnd& e) {
  const auto outcome = from_message(e.outcome());
  if (!outcome) {
    return "unknown outcome " + std::to_string(static_cast<std::uint32_t>(e.outcome())) +
           " (expected TIMEOUT, COLLISION or OUT_OF_BOUNDS)";
  }
  if (e.goal_reached() && *outcome != sim::Outcome::kTimeout) {
    return "goal_reached set on an episode that did not end by timeout";
  }
  if (!std::isfinite(e.episode_return()) || !std::isfinite(e.final_goal_distance_m()) ||
      e.final_goal_distance_m() < 0) {
    return "non-finite return or final goal distance";
  }
  const std::size_t n = e.trajectory_W().size();
  if (n != 0 && n != (static_cast<std::size_t>(e.length_steps()) + 1) * 3) {
    return "trajectory of " + std::to_string(n) + " floats for " +
           std::to_string(e.length_steps()) + " steps (expected (steps + 1) x 3)";
  }
  return "";
}

}  // namespace navrl::messages
