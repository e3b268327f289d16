// Which learner an actor obeys: the first heard, another only after silence; numbers far
// ahead refused until their stream has been silent (actors/learner_follower.h).
#include "actors/learner_follower.h"

#include <gtest/gtest.h>

namespace navrl::actors {
namespace {

using namespace std::chrono_literals;
using Verdict = LearnerFollower::Verdict;
using Clock = LearnerFollower::Clock;

const messages::LearnerIdentity kA{"01.0f.aa|0.0.1.c1", 100};
const messages::LearnerIdentity kB{"01.0f.bb|0.0.1.c1", 200};
constexpr double kSilenceS = 10;

TEST(LearnerFollower, FollowsTheFirstLearnerAndRefusesAnother) {
  LearnerFollower f(kSilenceS);
  const Clock::time_point t0{};
  EXPECT_EQ(f.check(LearnerFollower::kControl, kA, 1, 0, t0), Verdict::kFresh);
  f.accepted(LearnerFollower::kControl, kA, t0);
  EXPECT_TRUE(f.following());
  EXPECT_EQ(f.followed(), kA);
  EXPECT_EQ(f.check(LearnerFollower::kControl, kA, 2, 1, t0 + 1s), Verdict::kNext);
  // B's STOP with any number, and its weights, are refused while A talks.
  EXPECT_EQ(f.check(LearnerFollower::kControl, kB, 1'000'000'000, 1, t0 + 1s),
            Verdict::kOtherLearner);
  EXPECT_EQ(f.check(LearnerFollower::kPolicy, kB, 5, 0, t0 + 1s), Verdict::kOtherLearner);
  // A sample of the same GUID from another process start is another learner too.
  EXPECT_EQ(f.check(LearnerFollower::kControl, {kA.guid, 101}, 2, 1, t0 + 1s),
            Verdict::kOtherLearner);
}

TEST(LearnerFollower, AnotherLearnerIsFollowedOnceTheFirstIsSilent) {
  LearnerFollower f(kSilenceS);
  const Clock::time_point t0{};
  f.accepted(LearnerFollower::kPolicy, kA, t0);
  f.accepted(LearnerFollower::kControl, kA, t0 + 2s);
  // Silent since t0 + 2 s: 9 s later it is still followed, 11 s later no longer.
  EXPECT_EQ(f.check(LearnerFollower::kPolicy, kB, 7, 30, t0 + 11s), Verdict::kOtherLearner);
  EXPECT_EQ(f.check(LearnerFollower::kPolicy, kB, 7, 30, t0 + 13s), Verdict::kFresh);
  EXPECT_DOUBLE_EQ(f.silent_s(t0 + 13s), 11.0);
  f.accepted(LearnerFollower::kPolicy, kB, t0 + 13s);
  EXPECT_EQ(f.followed(), kB);
  // B's numbering is its own: its first control is fresh whatever A's numbers were, and
  // A is now the other learner.
  EXPECT_EQ(f.check(LearnerFollower::kControl, kB, 1, 5000, t0 + 13s), Verdict::kFresh);
  EXPECT_EQ(f.check(LearnerFollower::kControl, kA, 5001, 5000, t0 + 14s), Verdict::kOtherLearner);
}

TEST(LearnerFollower, NumberFarAheadIsRefusedUntilTheStreamWasSilent) {
  LearnerFollower f(kSilenceS);
  const Clock::time_point t0{};
  f.accepted(LearnerFollower::kControl, kA, t0);
  f.accepted(LearnerFollower::kPolicy, kA, t0);
  // last 40: 40 + kMaxLead is the farthest accepted, one more is refused.
  EXPECT_EQ(f.check(LearnerFollower::kControl, kA, 40 + kMaxLead, 40, t0 + 1s), Verdict::kNext);
  EXPECT_EQ(f.check(LearnerFollower::kControl, kA, 41 + kMaxLead, 40, t0 + 1s),
            Verdict::kTooFarAhead);
  EXPECT_EQ(f.check(LearnerFollower::kControl, kA, ~0ULL, 40, t0 + 1s), Verdict::kTooFarAhead);
  // Older numbers are the caller's staleness check, not refusals.
  EXPECT_EQ(f.check(LearnerFollower::kControl, kA, 3, 40, t0 + 1s), Verdict::kNext);
  // The policy stream keeps being heard, the control stream not: after 10 s of silence on
  // it, a far-ahead control starts the stream afresh (an actor cut off for long).
  f.accepted(LearnerFollower::kPolicy, kA, t0 + 11s);
  EXPECT_EQ(f.check(LearnerFollower::kControl, kA, 5000, 40, t0 + 11s), Verdict::kFresh);
  EXPECT_EQ(f.check(LearnerFollower::kPolicy, kA, 5000, 40, t0 + 11s), Verdict::kTooFarAhead);
}

TEST(LearnerFollower, ZeroSilenceNeverSwitches) {
  LearnerFollower f(0);
  const Clock::time_point t0{};
  f.accepted(LearnerFollower::kControl, kA, t0);
  EXPECT_EQ(f.check(LearnerFollower::kControl, kB, 1, 1, t0 + 10000s), Verdict::kOtherLearner);
  EXPECT_EQ(f.check(LearnerFollower::kControl, kA, 1 + 2 * kMaxLead, 1, t0 + 10000s),
            Verdict::kTooFarAhead);
}

TEST(LearnerFollower, AFirstStreamSampleOfTheFollowedLearnerIsFresh) {
  // Followed by its control: the first weights of a kind start that numbering (an actor
  // that outlived a learner holds versions of the previous one).
  LearnerFollower f(kSilenceS);
  const Clock::time_point t0{};
  f.accepted(LearnerFollower::kControl, kA, t0);
  EXPECT_EQ(f.check(LearnerFollower::kEncoder, kA, 3, 90000, t0), Verdict::kFresh);
}

}  // namespace
}  // namespace navrl::actors
