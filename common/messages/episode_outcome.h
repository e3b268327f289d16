#pragma once
// The one conversion between the C++ outcome type (sim::Outcome) and the EpisodeEnd
// message's wire enum (msg::EpisodeOutcome), for every writer and reader of the topic and
// for the learner's checkpointed episode window.

#include <optional>
#include <string>

#include "episode_end.h"
#include "sim/outcome.h"

namespace navrl::messages {

// Throws std::invalid_argument for kNone: an episode that has not ended has no message.
msg::EpisodeOutcome to_message(sim::Outcome outcome);

// nullopt for a value outside the enum (a corrupt sample, or a writer of a newer IDL):
// the receiver counts and drops it; it is never read as a timeout, the thesis' success.
std::optional<sim::Outcome> from_message(msg::EpisodeOutcome outcome);

// "" when the episode end is consistent enough to count: a known outcome, goal_reached
// only with a timeout (DESIGN.md §5), a finite return and final distance, and a trajectory
// of (length_steps + 1) x 3 floats or none. Else what is wrong with it.
std::string check_episode_end(const msg::EpisodeEnd& e);

}  // namespace navrl::messages
