// The run's progress rules: a level passes once its window is full and over the threshold,
// promotion follows unless the run was asked to stop there, and the stop criteria.
#include "learner/run_progress.h"

#include <gtest/gtest.h>

#include <sstream>

namespace navrl::learner {
namespace {

EpisodeRecord success(int level) {
  EpisodeRecord r;
  r.level = level;
  r.outcome = sim::Outcome::kTimeout;
  r.goal_reached = true;
  return r;
}

TEST(RunProgress, PromotesWhenTheWindowPassesAndRecordsWhen) {
  TrainConfig train;
  LearnerConfig learner;
  std::ostringstream log;
  RunProgress p(train, learner, log);
  Curriculum c(0, 7, "goal_reached", 0.9, 4);
  for (int i = 0; i < 3; ++i) c.add(success(0));
  EXPECT_FALSE(p.after_update(c, 10.0, 1000));  // window of 4 not full yet
  c.add(success(0));
  EXPECT_TRUE(p.after_update(c, 12.5, 1500));
  EXPECT_EQ(c.level(), 1);
  ASSERT_EQ(p.passed().count(0), 1u);
  EXPECT_EQ(p.passed().at(0).wall_s, 12.5);
  EXPECT_EQ(p.passed().at(0).env_steps, 1500);
  EXPECT_NE(log.str().find("level 0 passed"), std::string::npos);
  EXPECT_EQ(p.stop_reason(c, 1), "");
}

// A run told to stop at level 0, whose curriculum passes a level on a window of 2 at 0.9.
struct UntilLevel0 : ::testing::Test {
  static TrainConfig until_level_0() {
    TrainConfig t;
    t.until_level = 0;
    return t;
  }
  TrainConfig train = until_level_0();  // RunProgress keeps a copy: set before p
  LearnerConfig learner;
  std::ostringstream log;
  RunProgress p{train, learner, log};
  Curriculum c{0, 7, "goal_reached", 0.9, 2};
};

TEST_F(UntilLevel0, StopsInsteadOfPromoting) {
  c.add(success(0));
  c.add(success(0));
  EXPECT_FALSE(p.after_update(c, 1.0, 10));
  EXPECT_EQ(c.level(), 0);
  EXPECT_EQ(p.stop_reason(c, 1), "");  // passed once: a second, disjoint window must confirm
  c.add(success(0));
  EXPECT_FALSE(p.after_update(c, 2.0, 20));
  EXPECT_EQ(p.stop_reason(c, 2), "");  // the window still holds an episode of the first
  c.add(success(0));
  EXPECT_FALSE(p.after_update(c, 3.0, 30));
  EXPECT_EQ(c.level(), 0);
  EXPECT_EQ(p.stop_reason(c, 3),
            "level 0 passed its promotion threshold over two disjoint windows");
  EXPECT_EQ(p.passed().at(0).wall_s, 1.0);  // the pass is the first one
}

EpisodeRecord failure(int level) {
  EpisodeRecord r = success(level);
  r.outcome = sim::Outcome::kCollision;
  r.goal_reached = false;
  return r;
}

TEST_F(UntilLevel0, RearmsWhenTheConfirmingWindowFails) {
  c.add(success(0));
  c.add(success(0));
  p.after_update(c, 1.0, 10);  // armed
  c.add(failure(0));
  c.add(success(0));
  EXPECT_FALSE(p.after_update(c, 2.0, 20));
  EXPECT_EQ(p.stop_reason(c, 2), "");
  EXPECT_NE(log.str().find("level 0 not confirmed: goal_reached rate 0.500 over the next 2"),
            std::string::npos)
      << log.str();
  c.add(success(0));
  p.after_update(c, 3.0, 30);  // passes again: armed anew, not stopped
  EXPECT_EQ(p.stop_reason(c, 3), "");
  c.add(success(0));
  c.add(success(0));
  p.after_update(c, 4.0, 40);
  EXPECT_NE(p.stop_reason(c, 4), "");
}

TEST(RunProgress, IterationAndTimeBudgets) {
  TrainConfig train;
  train.max_iterations = 5;
  train.max_minutes = 1.0;
  LearnerConfig learner;
  std::ostringstream log;
  const RunProgress p(train, learner, log);
  const Curriculum c(0, 7, "goal_reached", 0.9, 2);
  EXPECT_EQ(p.stop_reason(c, 4), "");
  EXPECT_EQ(p.stop_reason(c, 5), "reached train.max_iterations = 5");
  EXPECT_EQ(p.budget_exhausted(59.0), "");
  EXPECT_NE(p.budget_exhausted(60.0), "");
  EXPECT_DOUBLE_EQ(p.time_left_s(45.0), 15.0);
  train.max_minutes = 0;
  EXPECT_LT(RunProgress(train, learner, log).time_left_s(45.0), 0);
}

}  // namespace
}  // namespace navrl::learner
