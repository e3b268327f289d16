// The one outcome conversion and the episode-end check: every outcome maps both ways, an
// unknown wire value is no outcome (never a timeout), inconsistent fields are named.
#include "messages/episode_outcome.h"

#include <gtest/gtest.h>

#include <cmath>

namespace navrl::messages {
namespace {

msg::EpisodeEnd valid_end() {
  msg::EpisodeEnd e;
  e.outcome(msg::TIMEOUT);
  e.goal_reached(true);
  e.length_steps(2);
  e.episode_return(10.f);
  e.final_goal_distance_m(0.5f);
  e.trajectory_W(std::vector<float>(9, 0.f));  // (2 + 1) points x 3
  return e;
}

TEST(EpisodeOutcome, EveryOutcomeMapsBothWays) {
  for (const sim::Outcome o :
       {sim::Outcome::kTimeout, sim::Outcome::kCollision, sim::Outcome::kOutOfBounds}) {
    const std::optional<sim::Outcome> back = from_message(to_message(o));
    ASSERT_TRUE(back.has_value());
    EXPECT_EQ(*back, o);
  }
  EXPECT_THROW(to_message(sim::Outcome::kNone), std::invalid_argument);
}

TEST(EpisodeOutcome, AnUnknownWireValueIsNoOutcomeNeverATimeout) {
  for (const std::uint32_t raw : {3u, 7u, 0xFFFFFFFFu}) {
    EXPECT_FALSE(from_message(static_cast<msg::EpisodeOutcome>(raw)).has_value()) << raw;
  }
  msg::EpisodeEnd e = valid_end();
  e.outcome(static_cast<msg::EpisodeOutcome>(42));
  EXPECT_NE(check_episode_end(e).find("unknown outcome 42"), std::string::npos);
}

TEST(EpisodeOutcome, CheckNamesInconsistentFields) {
  EXPECT_EQ(check_episode_end(valid_end()), "");
  msg::EpisodeEnd e = valid_end();
  e.outcome(msg::COLLISION);
  EXPECT_NE(check_episode_end(e).find("goal_reached"), std::string::npos);
  e = valid_end();
  e.episode_return(std::nanf(""));
  EXPECT_NE(check_episode_end(e).find("non-finite"), std::string::npos);
  e = valid_end();
  e.trajectory_W(std::vector<float>(7, 0.f));
  EXPECT_NE(check_episode_end(e).find("trajectory of 7 floats for 2 steps"), std::string::npos);
  e.trajectory_W({});  // no trajectory at all is allowed
  EXPECT_EQ(check_episode_end(e), "");
}

}  // namespace
}  // namespace navrl::messages
