// The training system as users run it: real `navrl learner` / `navrl actor` / `navrl train`
// processes over Fast DDS at a tiny size. Sync mode reproduces its metrics; killing an actor
// does not stall the learner and a restarted actor rejoins with the current weights; bad
// chunks injected by this test process are counted and dropped; control and weights that
// this test process publishes as another learner, or numbered far ahead, are refused; an
// actor joining late without VAE fine-tuning still gets the encoder published at the start;
// `navrl train` fills a run directory, resumes from its checkpoint, validates in the
// background and keeps the best policy, and ends with the reason when all its actors stop
// on their own.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "actors/actor_endpoints.h"
#include "actors/learner_follower.h"
#include "learner/learner.h"
#include "messages/experience_layout.h"
#include "messages/weights_codec.h"
#include "nets/policy_file.h"
#include "nets/policy_inference.h"
#include "nets/vae_inference.h"
#include "support/run_files.h"
#include "util/json.h"
#include "util/sections.h"
#include "util/subprocess.h"

namespace navrl {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using namespace testing_support;

// A tiny run: 4 envs per actor, 64 steps per iteration, VAE fine-tuning every 2 iterations.
// `extra`: YAML before the run's; `ppo_extra`: more keys of its ppo map (", key: value").
std::string write_config(const std::string& dir, const std::string& run_id, const std::string& mode,
                         int max_iterations, const std::string& extra = "",
                         const std::string& ppo_extra = "") {
  const std::string path = dir + "/test_config.yaml";
  std::ofstream f(path);
  f << extra;
  f << "run: {run_id: " << run_id << ", run_dir: " << dir << "/run, seed: 3}\n"
    << "ppo: {mode: " << mode << ", steps_per_iteration: 64, minibatch: 32, mini_epochs: 2"
    << ppo_extra << "}\n"
    << "actor: {num_envs: 4, depth_every: 8, heartbeat_ms: 200}\n"
    << "learner: {vae_every: 2, vae_batch: 4, vae_steps: 1, reservoir_frames: 64,\n"
    << "          checkpoint_every: 2, actor_timeout_s: 1.5, sync_timeout_s: 20}\n"
    << "train: {max_minutes: 3, max_iterations: " << max_iterations << "}\n";
  return path;
}

// The learning test's run and margins (calibrated in ShortSyncRunLearnsToReachTheGoal).
constexpr int kLearnSteps = 512;
constexpr int kLearnIterations = 80;
constexpr std::size_t kLearnEarlyRow = 5;
constexpr double kLearnGoalGain = 0.15;
constexpr double kLearnReturnGain = 50.0;

std::unique_ptr<ChildProcess> start(const std::vector<std::string>& args, const std::string& log) {
  std::vector<std::string> argv{NAVRL_BINARY};
  argv.insert(argv.end(), args.begin(), args.end());
  return start_logged(argv, log);
}

// Two runs side by side (different run ids, so different topics): timing differs, the
// learning must not. `extra`, `ppo_extra`: added to the tiny run's config (write_config).
// `first`, when given, gets the first run's metrics.
void expect_sync_runs_identical(const std::string& name, const std::string& extra,
                                const std::string& ppo_extra = "", Csv* first = nullptr) {
  std::vector<std::string> dirs;
  std::vector<std::unique_ptr<ChildProcess>> learners, actors;
  for (int r = 0; r < 2; ++r) {
    const std::string dir = tmp_dir(name + std::to_string(r));
    const std::string cfg =
        write_config(dir, name + std::to_string(r) + "-" + std::to_string(getpid()), "sync", 4,
                     extra, ppo_extra);
    learners.push_back(start({"learner", "--config", cfg}, dir + "/learner.log"));
    actors.push_back(start({"actor", "--config", cfg, "--id", "0"}, dir + "/actor.log"));
    dirs.push_back(dir);
  }
  for (int r = 0; r < 2; ++r) {
    ASSERT_EQ(learners[r]->wait(150s).value_or(-1), 0) << slurp(dirs[r] + "/learner.log");
    EXPECT_EQ(actors[r]->wait(30s).value_or(-1), 0) << slurp(dirs[r] + "/actor.log");
  }
  const Csv a = read_csv(dirs[0] + "/run/metrics.csv"), b = read_csv(dirs[1] + "/run/metrics.csv");
  ASSERT_EQ(a.rows.size(), 4u) << slurp(dirs[0] + "/learner.log");
  ASSERT_EQ(b.rows.size(), 4u) << slurp(dirs[1] + "/learner.log");
  const std::vector<std::string> timing = {"wall_s", "env_steps_per_s", "update_s", "iteration_s",
                                           "actors_alive"};
  int compared = 0;
  for (std::size_t row = 0; row < 4; ++row) {
    for (const std::string& col : a.header) {
      if (std::find(timing.begin(), timing.end(), col) != timing.end()) continue;
      EXPECT_EQ(a.get(row, col), b.get(row, col)) << "iteration " << row + 1 << " column " << col;
      ++compared;
    }
  }
  EXPECT_GT(compared, 100);
  EXPECT_EQ(a.get(3, "encoder_version"), "3");  // two VAE rounds took part (iterations 2, 4)
  EXPECT_NE(a.get(3, "vae_loss"), "");
  EXPECT_EQ(a.get(3, "dropped_total"), "0");
  if (first) *first = a;
}

TEST(Training, SyncModeGivesIdenticalMetricsForTheSameSeed) {
  expect_sync_runs_identical("sync", "");
}

// The GRU policy too: actors carry its state across chunks, the learner runs BPTT from the
// chunks' start states; neither may depend on timing.
TEST(Training, SyncModeWithAGruPolicyGivesIdenticalMetricsForTheSameSeed) {
  expect_sync_runs_identical("syncgru", "policy: {recurrent: gru, rnn_units: 16}\n");
}

// ppo.mirror_coef: the actors send each step's flipped-image latent too (obs_dim 141), the
// learner's loss reads them; every chunk is admitted and the loss is reported.
TEST(Training, SyncModeWithTheMirrorLossGivesIdenticalMetricsForTheSameSeed) {
  Csv metrics;
  expect_sync_runs_identical("syncmirror", "policy: {recurrent: gru, rnn_units: 16}\n",
                             ", mirror_coef: 1", &metrics);
  ASSERT_EQ(metrics.rows.size(), 4u);
  for (std::size_t row = 0; row < 4; ++row) {
    EXPECT_GT(std::stod(metrics.get(row, "mirror_loss")), 0.0) << "iteration " << row + 1;
  }
}

// Bad chunks on the run's experience topic, written by this (test) process.
void inject_bad_chunks(const std::string& run_id) {
  RunConfig run;
  run.run_id = run_id;
  DdsConfig dds;
  dds::Participant p(run, dds);
  actors::ActorEndpoints io(p);
  ASSERT_TRUE(io.experience.wait_for_readers(1, 10s));
  auto make = [&](std::uint32_t T, std::uint64_t version) {
    msg::ExperienceChunkV2 c;
    messages::resize_chunk(c, messages::ChunkShape{T, 4, 77, 3});
    c.run_id(run_id);
    c.actor_id(77);
    c.policy_version(version);
    c.encoder_version(1);
    messages::seal_chunk(c);
    return c;
  };
  msg::ExperienceChunkV2 corrupt = make(8, 3);
  corrupt.obs()[5] = 42.f;  // after sealing: checksum mismatch
  ASSERT_TRUE(io.experience.write(corrupt));
  ASSERT_TRUE(io.experience.write(make(4, 3)));        // wrong horizon
  ASSERT_TRUE(io.experience.write(make(8, 1000000)));  // from the future
  ASSERT_TRUE(io.experience.write(make(8, 1)));        // long stale (async lag 2)
  ASSERT_TRUE(io.experience.wait_for_acknowledgments(10s));
  // An episode end whose outcome no IDL value names, claiming the goal: it must be counted
  // and dropped, never read as a timeout (the thesis' success).
  ASSERT_TRUE(io.episode_end.wait_for_readers(1, 10s));
  msg::EpisodeEnd e;
  e.run_id(run_id);
  e.actor_id(77);
  e.outcome(static_cast<msg::EpisodeOutcome>(7));
  e.goal_reached(true);
  e.length_steps(3);
  ASSERT_TRUE(io.episode_end.write(e));
  ASSERT_TRUE(io.episode_end.wait_for_acknowledgments(10s));
}

TEST(Training, ActorKilledAndRestartedWhileBadChunksAreDropped) {
  const std::string dir = tmp_dir("faults");
  const std::string run_id = "faults-" + std::to_string(getpid());
  const std::string cfg = write_config(dir, run_id, "async", 0);
  const std::string metrics = dir + "/run/metrics.csv";
  const LogsOnFailure logs{{dir + "/learner.log", dir + "/actor0.log", dir + "/actor1.log"}};
  auto learner = start({"learner", "--config", cfg}, dir + "/learner.log");
  auto a0 = start({"actor", "--config", cfg, "--id", "0"}, dir + "/actor0.log");
  auto a1 = start({"actor", "--config", cfg, "--id", "1"}, dir + "/actor1.log");
  auto rows = [&] { return read_csv(metrics).rows.size(); };
  ASSERT_TRUE(eventually([&] { return rows() >= 5; }, 90s)) << slurp(dir + "/learner.log");

  a1->signal(SIGKILL);
  ASSERT_EQ(a1->wait(10s).value_or(-1), 128 + SIGKILL);
  const std::size_t at_kill = rows();
  // The learner carries on with actor 0 alone and notices actor 1 is gone.
  ASSERT_TRUE(eventually([&] { return rows() >= at_kill + 5; }, 60s))
      << slurp(dir + "/learner.log");
  ASSERT_TRUE(eventually(
      [&] {
        const Csv c = read_csv(metrics);
        return c.get(c.rows.size() - 1, "actors_alive") == "1";
      },
      30s));

  inject_bad_chunks(run_id);

  // A restarted actor 1 gets the current (not the first) weights at once and contributes.
  const Csv before = read_csv(metrics);
  const int version_now = std::stoi(before.get(before.rows.size() - 1, "policy_version"));
  a1 = start({"actor", "--config", cfg, "--id", "1"}, dir + "/actor1b.log");
  ASSERT_TRUE(eventually(
      [&] {
        return slurp(dir + "/actor1b.log").find("running with policy v") != std::string::npos;
      },
      60s))
      << slurp(dir + "/actor1b.log");
  const std::string log1 = slurp(dir + "/actor1b.log");
  const std::size_t at = log1.find("running with policy v");
  EXPECT_GE(std::stoi(log1.substr(at + 21)), version_now) << log1;
  ASSERT_TRUE(eventually(
      [&] {
        const Csv c = read_csv(metrics);
        return c.get(c.rows.size() - 1, "actors_alive") == "2";
      },
      30s));
  const std::size_t at_rejoin = rows();
  ASSERT_TRUE(eventually([&] { return rows() >= at_rejoin + 3; }, 60s));

  learner->signal(SIGINT);
  ASSERT_EQ(learner->wait(60s).value_or(-1), 0) << slurp(dir + "/learner.log");
  EXPECT_EQ(a0->wait(30s).value_or(-1), 0);  // the learner's STOP ends the actors
  EXPECT_EQ(a1->wait(30s).value_or(-1), 0);
  const Csv c = read_csv(metrics);
  const std::size_t last = c.rows.size() - 1;
  EXPECT_GE(std::stod(c.get(last, "dropped_malformed")), 3) << slurp(dir + "/learner.log");
  EXPECT_GE(std::stod(c.get(last, "dropped_stale")), 1);
  const std::string learner_log = slurp(dir + "/learner.log");
  EXPECT_NE(learner_log.find("dropped a chunk (malformed)"), std::string::npos);
  EXPECT_NE(learner_log.find("dropped a chunk (shape)"), std::string::npos);
  EXPECT_NE(learner_log.find("dropped a chunk (future_version)"), std::string::npos);
  EXPECT_NE(learner_log.find("dropped an episode end of actor 77 (unknown outcome 7"),
            std::string::npos);
  EXPECT_EQ(c.get(last, "dropped_episode_ends"), "1");
  EXPECT_TRUE(fs::exists(dir + "/run/checkpoints/latest.ckpt"));
}

// Without VAE fine-tuning (learner.vae_every 0) the encoder is published once, at the start,
// and a policy every iteration after it: an actor that joins later must still receive that
// encoder (KEEP_LAST 1 per weights kind) and contribute, not wait for it forever.
TEST(Training, ActorJoiningLateWithoutVaeFineTuningGetsTheEncoder) {
  const std::string dir = tmp_dir("late");
  const std::string cfg = dir + "/late_config.yaml";
  std::ofstream(cfg)
      << "run: {run_id: late-" << getpid() << ", run_dir: " << dir << "/run, seed: 3}\n"
      << "ppo: {mode: async, steps_per_iteration: 64, minibatch: 32, mini_epochs: 2}\n"
      << "actor: {num_envs: 4, depth_every: 8, heartbeat_ms: 200}\n"
      << "learner: {vae_every: 0, checkpoint_every: 0, validate_every: 0,\n"
      << "          actor_timeout_s: 1.5}\n"
      << "train: {max_minutes: 3, max_iterations: 0}\n";
  const std::string metrics = dir + "/run/metrics.csv";
  const LogsOnFailure logs{{dir + "/learner.log", dir + "/actor0.log", dir + "/actor1.log"}};
  auto learner = start({"learner", "--config", cfg}, dir + "/learner.log");
  auto a0 = start({"actor", "--config", cfg, "--id", "0"}, dir + "/actor0.log");
  // Five iterations: five policies written after the one encoder.
  ASSERT_TRUE(eventually([&] { return read_csv(metrics).rows.size() >= 5; }, 90s));

  auto a1 = start({"actor", "--config", cfg, "--id", "1"}, dir + "/actor1.log");
  ASSERT_TRUE(eventually(
      [&] { return slurp(dir + "/actor1.log").find("running with policy v") != std::string::npos; },
      30s));
  EXPECT_NE(slurp(dir + "/actor1.log").find(" encoder v1 at level"), std::string::npos);
  const std::size_t at_join = read_csv(metrics).rows.size();
  ASSERT_TRUE(eventually([&] { return read_csv(metrics).rows.size() >= at_join + 3; }, 60s));

  learner->signal(SIGINT);
  ASSERT_EQ(learner->wait(60s).value_or(-1), 0);
  EXPECT_EQ(a0->wait(30s).value_or(-1), 0);
  EXPECT_EQ(a1->wait(30s).value_or(-1), 0);
  // Its last line: "actor 1: stopped (...) after <steps> env steps, <chunks> chunks, ...".
  const std::string log1 = slurp(dir + "/actor1.log");
  const std::size_t chunks = log1.find(" env steps, ", log1.find("actor 1: stopped"));
  ASSERT_NE(chunks, std::string::npos) << log1;
  EXPECT_GT(std::stoi(log1.substr(chunks + 12)), 0) << log1;
}

// An actor whose chunks take longer than learner.actor_timeout_s (here 64 steps of 16 envs,
// ~2 s on this machine, against a 1 s timeout) is alive all the same: it sends its heartbeat
// within chunks, not only between them, and the learner never counts it as gone.
TEST(Training, ActorWithChunksLongerThanTheTimeoutIsNotCountedGone) {
  const std::string dir = tmp_dir("longchunk");
  const std::string cfg = dir + "/long_config.yaml";
  std::ofstream(cfg)
      << "run: {run_id: long-" << getpid() << ", run_dir: " << dir << "/run, seed: 4}\n"
      << "ppo: {mode: async, horizon: 64, steps_per_iteration: 1024, minibatch: 256,\n"
      << "      mini_epochs: 1}\n"
      << "actor: {num_envs: 16, depth_every: 0, heartbeat_ms: 200}\n"
      << "learner: {vae_every: 0, checkpoint_every: 0, validate_every: 0,\n"
      << "          actor_timeout_s: 1.0}\n"
      << "train: {max_minutes: 3, max_iterations: 3}\n";
  const LogsOnFailure logs{{dir + "/learner.log", dir + "/actor.log"}};
  auto learner = start({"learner", "--config", cfg}, dir + "/learner.log");
  auto actor = start({"actor", "--config", cfg, "--id", "0"}, dir + "/actor.log");
  ASSERT_EQ(learner->wait(180s).value_or(-1), 0);
  EXPECT_EQ(actor->wait(30s).value_or(-1), 0);
  ASSERT_EQ(read_csv(dir + "/run/metrics.csv").rows.size(), 3u);
  const std::string log = slurp(dir + "/learner.log");
  EXPECT_EQ(log.find("counted as gone"), std::string::npos) << log;
}

// Learning, not only running: a short sync run at level 0 (no obstacles, spawn and goal
// within 6 m) must raise the goal-reached rate and the mean return of its last 100 episodes
// by margins that a policy left at its initialisation, or one pushed the wrong way by a
// broken gradient sign, does not reach. Measured with this config (seed 5, 80 iterations of
// 512 steps, ~90 s on the 2-core Xeon): goal reached 0 -> 0.41, return 89 -> 270; with
// ppo.lr 1e-8: 0 -> 0.01, 104 -> 101; with the loss negated: 0 -> 0, 47 -> 20. The late goal
// rate varies a lot with the seed and the encoder's rounding: on the Zen 5 (bf16 encoder,
// commit bb18915) seeds 5-8 gave 0.29, 0.51, 0.76, 0.25, and with the fp32 encoder seeds 5-7
// 0.60, 0.67, 0.56 (returns +110 to +220 in all). So the goal margin is 0.15, half the
// smallest gain seen and far above the broken runs' 0.01.
TEST(Training, ShortSyncRunLearnsToReachTheGoal) {
  const std::string dir = tmp_dir("learns");
  const std::string path = dir + "/learn_config.yaml";
  std::ofstream(path)
      << "run: {run_id: learns-" << getpid() << ", run_dir: " << dir << "/run, seed: 5}\n"
      << "sim: {level: 0}\n"
      << "ppo: {mode: sync, steps_per_iteration: " << kLearnSteps
      << ", minibatch: 128, mini_epochs: 8}\n"
      << "actor: {num_envs: 16, depth_every: 0, heartbeat_ms: 200}\n"
      << "learner: {vae_every: 0, checkpoint_every: 0, validate_every: 0, episode_window: 100,\n"
      << "          promote_threshold: 1.0}\n"
      << "train: {max_minutes: 6, max_iterations: " << kLearnIterations << "}\n";
  const LogsOnFailure logs{{dir + "/learner.log", dir + "/actor.log"}};
  auto learner = start({"learner", "--config", path}, dir + "/learner.log");
  auto actor = start({"actor", "--config", path, "--id", "0"}, dir + "/actor.log");
  ASSERT_EQ(learner->wait(420s).value_or(-1), 0);
  EXPECT_EQ(actor->wait(30s).value_or(-1), 0);
  const Csv c = read_csv(dir + "/run/metrics.csv");
  ASSERT_EQ(c.rows.size(), static_cast<std::size_t>(kLearnIterations));
  // Rates over the last 100 episodes: at the start (the initial policy's episodes) and at
  // the end.
  const std::size_t early = kLearnEarlyRow, late = c.rows.size() - 1;
  const double goal_early = std::stod(c.get(early, "goal_reached_rate"));
  const double goal_late = std::stod(c.get(late, "goal_reached_rate"));
  const double return_early = std::stod(c.get(early, "mean_return"));
  const double return_late = std::stod(c.get(late, "mean_return"));
  std::cerr << "learning: goal reached " << goal_early << " -> " << goal_late << ", return "
            << return_early << " -> " << return_late << "\n";
  EXPECT_GE(goal_late, goal_early + kLearnGoalGain);
  EXPECT_GE(return_late, return_early + kLearnReturnGain);
}

TEST(Training, TrainFillsTheRunDirectoryAndResumes) {
  const std::string dir = tmp_dir("train");
  const std::string cfg = write_config(dir, "train-" + std::to_string(getpid()), "async", 4);
  const std::string run = dir + "/run";
  auto t = start({"train", "--config", cfg, "--run-dir", run, "--actors", "1"}, dir + "/train.log");
  ASSERT_EQ(t->wait(150s).value_or(-1), 0) << slurp(dir + "/train.log");
  for (const char* f : {"config.yaml", "metrics.csv", "summary.json", "plots/training.png",
                        "checkpoints/latest.ckpt", "logs/learner.log", "logs/actor_0.log"}) {
    EXPECT_TRUE(fs::exists(run + "/" + f)) << f;
  }
  Csv c = read_csv(run + "/metrics.csv");
  for (const char* col :
       {"iteration", "wall_s", "env_steps", "level", "timeout_rate", "goal_reached_rate"}) {
    EXPECT_NE(std::find(c.header.begin(), c.header.end(), col), c.header.end()) << col;
  }
  ASSERT_EQ(c.rows.size(), 4u);
  EXPECT_NE(slurp(dir + "/train.log").find("run directory " + run), std::string::npos);

  t = start({"train", "--config", cfg, "--run-dir", run, "--actors", "1", "--resume", "--set",
             "train.max_iterations=6"},
            dir + "/train2.log");
  ASSERT_EQ(t->wait(150s).value_or(-1), 0) << slurp(dir + "/train2.log");
  c = read_csv(run + "/metrics.csv");
  ASSERT_EQ(c.rows.size(), 6u) << slurp(dir + "/train2.log");
  for (std::size_t i = 0; i < 6; ++i) EXPECT_EQ(c.get(i, "iteration"), std::to_string(i + 1));
  EXPECT_NE(slurp(run + "/logs/learner.log").find("resumed from"), std::string::npos);
}

// Validation runs beside training in `navrl eval` children: rounds that finish write their
// JSON and keep the best policy as checkpoints/best.ckpt (which `navrl eval` flies); a round
// that falls due while the previous one still runs is skipped and says so, and the run waits
// at its end for the round still running. The run has
// obstacle caps in half its episodes, so each round flies worlds without and with them, and
// walls in half its worlds, which each pass hands on to its `navrl eval`.
TEST(Training, TrainValidatesInTheBackgroundKeepsTheBestAndLogsSkippedRounds) {
  const std::string dir = tmp_dir("validate");
  constexpr int kIterations = 60;
  const std::string cfg =
      write_config(dir, "validate-" + std::to_string(getpid()), "async", kIterations);
  const std::string run = dir + "/run";
  const LogsOnFailure logs{{dir + "/train.log", run + "/validation/eval.log"}};
  auto t = start({"train", "--config", cfg, "--run-dir", run, "--actors", "1", "--set",
                  "learner.validate_every=2", "--set", "learner.validate_episodes=2", "--set",
                  "learner.validate_levels=1", "--set", "sim.obstacle_cap_m=1", "--set",
                  "sim.obstacle_cap_fraction=0.5", "--set", "sim.wall_fraction=0.5"},
                 dir + "/train.log");
  ASSERT_EQ(t->wait(240s).value_or(-1), 0);
  const std::string log = slurp(run + "/logs/learner.log");
  EXPECT_EQ(log.find(" failed (exit"), std::string::npos);
  EXPECT_EQ(log.find("has no goal_reached_rate"), std::string::npos);
  int validated = 0, skipped = 0;
  for (int it = 2; it <= kIterations; it += 2) {
    const std::string stem = run + "/validation/it" + std::to_string(it);
    // The capped pass starts once the uncapped one has written its results.
    const bool json = fs::exists(stem + "_cap1.json");
    if (json) {
      EXPECT_TRUE(fs::exists(stem + ".json")) << "iteration " << it;
    }
    const bool skip =
        log.find("validation of iteration " + std::to_string(it) + " skipped") != std::string::npos;
    EXPECT_FALSE((json || fs::exists(stem + ".json")) && skip) << "iteration " << it;
    validated += json;
    skipped += skip;
  }
  // Every due round ran or was skipped: the run waits for the one still running at its end.
  EXPECT_GE(validated + skipped, kIterations / 2)
      << validated << " validated, " << skipped << " skipped";
  // Rounds the learner took in kept their policy as best.ckpt and are scored in metrics.csv
  // (the one the run waited for in a row of its own after the last iteration's), and navrl
  // eval flies best.ckpt.
  ASSERT_TRUE(fs::exists(run + "/checkpoints/best.ckpt")) << log;
  EXPECT_GE(validated, 1);
  EXPECT_NE(log.find("level 1 capped 1 m "), std::string::npos) << log;
  int taken_in = 0;
  for (std::size_t at = log.find(": goal reached "); at != std::string::npos;
       at = log.find(": goal reached ", at + 1)) {
    ++taken_in;
  }
  const Csv c = read_csv(run + "/metrics.csv");
  int scored = 0;
  for (std::size_t row = 0; row < c.rows.size(); ++row)
    scored += !c.get(row, "val_goal_reached").empty();
  EXPECT_EQ(scored, taken_in) << taken_in << " rounds taken in";
  const std::string waited = "waiting for the validation round of iteration ";
  if (const std::size_t at = log.find(waited); at != std::string::npos) {
    const std::string it =
        log.substr(at + waited.size(), log.find(' ', at + waited.size()) - at - waited.size());
    ASSERT_GE(c.rows.size(), 2u);
    const std::size_t last = c.rows.size() - 1;
    EXPECT_EQ(c.get(last, "val_iteration"), it) << "the round the run waited for";
    EXPECT_EQ(c.get(last, "iteration"), c.get(last - 1, "iteration"));
    EXPECT_TRUE(c.get(last, "goal_reached_rate").empty()) << "a validation row repeats no rates";
  }
  auto e = start({"eval", "--checkpoint", run + "/checkpoints/best.ckpt", "--layouts", "level0",
                  "--episodes", "2", "--no-baseline", "-o", dir + "/eval"},
                 dir + "/eval.log");
  EXPECT_EQ(e->wait(120s).value_or(-1), 0) << slurp(dir + "/eval.log");
}

std::string last_line_of(const std::string& text) {
  std::istringstream in(text);
  std::string line, last;
  while (std::getline(in, line)) {
    if (!line.empty()) last = line;
  }
  return last;
}

// This test process on a running `navrl train`'s topics, as a participant of its own.
class RunPeer {
 public:
  explicit RunPeer(const std::string& run_id)
      : participant_(run_config(run_id), DdsConfig{}),
        control(participant_, dds::TopicKind::kControl),
        weights(participant_, dds::TopicKind::kWeights),
        learner_control(participant_, dds::TopicKind::kControl),
        status(participant_, dds::TopicKind::kActorStatus) {}

  // The newest heartbeat of each actor, after taking what arrived.
  const std::map<std::uint32_t, msg::ActorStatus>& heartbeats() {
    msg::ActorStatus s;
    while (status.take(s)) beats_[s.actor_id()] = s;
    return beats_;
  }
  // True once `n` actors have sent a chunk.
  bool actors_running(std::size_t n) {
    std::size_t running = 0;
    for (const auto& [id, s] : heartbeats()) running += s.chunks_sent() > 0 ? 1 : 0;
    return running >= n;
  }
  // The least of `field` over the actors' newest heartbeats.
  template <class Field>
  std::uint64_t least(Field field) {
    std::uint64_t v = ~0ULL;
    for (const auto& [id, s] : heartbeats()) v = std::min<std::uint64_t>(v, field(s));
    return beats_.empty() ? 0 : v;
  }

 private:
  static RunConfig run_config(const std::string& run_id) {
    RunConfig run;
    run.run_id = run_id;
    return run;
  }
  dds::Participant participant_;
  std::map<std::uint32_t, msg::ActorStatus> beats_;

 public:
  dds::Writer<msg::ControlPubSubType> control;
  dds::Writer<msg::WeightsPubSubType> weights;
  dds::Reader<msg::ControlPubSubType> learner_control;
  dds::Reader<msg::ActorStatusPubSubType> status;
};

// Publishes with `write` until every actor's counter (`field` of its heartbeat) has gone
// above `before`: the readers keep only the newest sample (KEEP_LAST 1), so the learner's
// own next sample can replace one before an actor takes it.
template <class Write, class Field>
bool refused_by_every_actor(RunPeer& peer, Write write, Field field, std::uint64_t before) {
  for (int attempt = 0; attempt < 5; ++attempt) {
    if (!write()) return false;
    if (eventually([&] { return peer.least(field) > before; }, 3s)) return true;
  }
  return false;
}

TEST(Training, ControlAndWeightsOfAnotherLearnerOrFarAheadAreRefused) {
  // Long enough (~15 s on 2 Zen 5 cores) that the run outlives the samples injected below:
  // at 30 iterations it ended in 3 s, and its STOP reached the actors before the last
  // injected sample did (CI, 2026-12-23).
  constexpr int kIterations = 150;  // below learner.validate_every (200): no validation row
  const std::string dir = tmp_dir("foreign");
  const std::string run_id = "foreign-" + std::to_string(getpid());
  const std::string cfg = write_config(dir, run_id, "async", kIterations);
  const std::string run = dir + "/run";
  const LogsOnFailure logs{
      {dir + "/train.log", run + "/logs/actor_0.log", run + "/logs/actor_1.log"}};
  auto t = start({"train", "--config", cfg, "--run-dir", run, "--actors", "2"}, dir + "/train.log");
  RunPeer peer(run_id);
  ASSERT_TRUE(eventually([&] { return peer.actors_running(2); }, 90s));
  // The learner's identity and numbering, from its control (TRANSIENT_LOCAL).
  msg::Control real;
  ASSERT_TRUE(eventually([&] { return peer.learner_control.take(real); }, 10s));
  const messages::LearnerIdentity learner = messages::learner_of(real);
  ASSERT_FALSE(learner.guid.empty());
  const messages::LearnerIdentity foreign{"01.0f.de.ad.be.ef.00.00.00.00.00.00|0.0.1.c1", 42};
  auto refused_control = [](const msg::ActorStatus& s) { return s.refused_control(); };
  auto refused_weights = [](const msg::ActorStatus& s) { return s.refused_weights(); };

  // The sample that stopped both actors of a run before: STOP, far ahead, another learner.
  msg::Control stop = real;
  stop.command(msg::STOP);
  stop.sequence_number(real.sequence_number() + 1'000'000'000);
  messages::set_learner(stop, foreign);
  ASSERT_TRUE(refused_by_every_actor(
      peer, [&] { return peer.control.write(stop); }, refused_control, 0));
  // The learner's own identity, copied: a STOP numbered far ahead.
  msg::Control forged = real;
  forged.command(msg::STOP);
  forged.sequence_number(real.sequence_number() + 10 * actors::kMaxLead);
  ASSERT_TRUE(refused_by_every_actor(
      peer, [&] { return peer.control.write(forged); }, refused_control, 1));
  // Policy weights a version above the actors', from the other learner; then from the
  // learner's identity, far ahead. Sealed correctly, so only the identity and the number
  // can refuse them.
  const std::uint64_t version =
      peer.least([](const msg::ActorStatus& s) { return s.policy_version(); });
  auto policy = [&](std::uint64_t v, const messages::LearnerIdentity& from) {
    return messages::make_weights(run_id, msg::POLICY, v, nets::kPolicyArchitecture,
                                  std::vector<std::uint8_t>(4096, 0x5a), from);
  };
  ASSERT_TRUE(refused_by_every_actor(
      peer, [&] { return peer.weights.write(policy(version + 1, foreign)); }, refused_weights, 0));
  ASSERT_TRUE(refused_by_every_actor(
      peer, [&] { return peer.weights.write(policy(version + 10 * actors::kMaxLead, learner)); },
      refused_weights, 1));

  // The training runs to its last iteration, and the learner's STOP still ends the actors.
  ASSERT_EQ(t->wait(120s).value_or(-1), 0);
  EXPECT_EQ(read_csv(run + "/metrics.csv").rows.size(), static_cast<std::size_t>(kIterations));
  for (int a = 0; a < 2; ++a) {
    const std::string log = slurp(run + "/logs/actor_" + std::to_string(a) + ".log");
    EXPECT_NE(log.find("second learner " + messages::describe(foreign) + " on run '" + run_id +
                       "': ignored its control; following " + messages::describe(learner)),
              std::string::npos)
        << log;
    EXPECT_NE(log.find("second learner " + messages::describe(foreign) + " on run '" + run_id +
                       "': ignored its policy weights"),
              std::string::npos);
    EXPECT_NE(log.find("refused control " + std::to_string(forged.sequence_number()) +
                       " of learner " + messages::describe(learner) + ": more than 1000 ahead"),
              std::string::npos);
    EXPECT_NE(log.find("refused policy weights " + std::to_string(version + 10 * actors::kMaxLead) +
                       " of learner " + messages::describe(learner)),
              std::string::npos);
    const std::string last = last_line_of(log);
    EXPECT_NE(last.find("stopped (STOP from learner " + messages::describe(learner) + ")"),
              std::string::npos)
        << last;
  }
  const std::string learner_log = slurp(run + "/logs/learner.log");
  EXPECT_NE(learner_log.find("another learner (" + messages::describe(foreign) +
                             ") publishes on run '" + run_id + "'"),
            std::string::npos);
  EXPECT_NE(learner_log.find("a control sample in this learner's name"), std::string::npos);
  EXPECT_EQ(read_json_number(run + "/summary.json", {"other_learners"}).value_or(-1), 2);
  // The learner saw each actor confirm its STOP (it repeats the STOP until they do).
  const std::size_t stopping = learner_log.find(learner::kStoppingActors);
  ASSERT_NE(stopping, std::string::npos) << learner_log;
  for (int a = 0; a < 2; ++a) {
    EXPECT_NE(learner_log.find("learner: actor " + std::to_string(a) + " stopped", stopping),
              std::string::npos)
        << learner_log.substr(stopping);
  }
  EXPECT_EQ(learner_log.find("did not confirm the STOP"), std::string::npos);
}

TEST(Training, TrainEndsWithTheReasonWhenAllItsActorsStopOnTheirOwn) {
  const std::string dir = tmp_dir("gone");
  const std::string run_id = "gone-" + std::to_string(getpid());
  const std::string cfg = write_config(dir, run_id, "async", 0);
  const std::string run = dir + "/run";
  const LogsOnFailure logs{{dir + "/train.log"}};
  auto t = start({"train", "--config", cfg, "--run-dir", run, "--actors", "2"}, dir + "/train.log");
  RunPeer peer(run_id);
  ASSERT_TRUE(eventually([&] { return peer.actors_running(2); }, 90s));
  // Both actors end as a stray signal (or an obeyed STOP) would end them: cleanly, exit 0.
  for (const auto& [id, s] : peer.heartbeats())
    ASSERT_EQ(kill(static_cast<pid_t>(s.pid()), SIGTERM), 0);
  const auto stopped = std::chrono::steady_clock::now();
  // The learner would wait for experience until its 3-minute budget.
  ASSERT_EQ(t->wait(60s).value_or(-1), 3);
  EXPECT_LT(std::chrono::steady_clock::now() - stopped, 30s);
  const std::string log = slurp(dir + "/train.log");
  EXPECT_NE(log.find("all 2 actor(s) stopped while the learner runs on (it did not tell them to)"),
            std::string::npos);
  for (const char* line :
       {"actor 0 exited with code 0", "actor 1 exited with code 0",
        ".log: actor 0: stopped (signal) after", ".log: actor 1: stopped (signal) after"}) {
    EXPECT_NE(log.find(line), std::string::npos) << line;
  }
  EXPECT_TRUE(fs::exists(run + "/checkpoints/latest.ckpt"));  // the learner stopped cleanly
}

// sim.dynamics=first_order with parameters identified by navrl sysid trains, and its
// checkpoint evaluates with the Ceres planner's baseline columns beside the policy.
TEST(Training, FirstOrderDynamicsFromSysidTrainsAndEvaluatesBesideThePlanner) {
  const std::string dir = tmp_dir("first_order");
  auto id =
      start({"sysid", "--excite", "rigid_body", "--duration", "60", "-o", dir + "/params.yaml"},
            dir + "/sysid.log");
  ASSERT_EQ(id->wait(60s).value_or(-1), 0) << slurp(dir + "/sysid.log");
  const std::string cfg = write_config(dir, "fo-" + std::to_string(getpid()), "async", 2);
  const std::string run = dir + "/run";
  auto t =
      start({"train", "--config", cfg, "--run-dir", run, "--actors", "1", "--set",
             "sim.dynamics=first_order", "--set", "sim.first_order_params=" + dir + "/params.yaml"},
            dir + "/train.log");
  ASSERT_EQ(t->wait(150s).value_or(-1), 0) << slurp(dir + "/train.log");
  EXPECT_EQ(read_csv(run + "/metrics.csv").rows.size(), 2u);
  EXPECT_NE(slurp(run + "/config.yaml").find("dynamics: \"first_order\""), std::string::npos);
  const std::string out = dir + "/eval";
  auto e = start({"eval", "--checkpoint", run + "/checkpoints/latest.ckpt", "--episodes", "2",
                  "--layouts", "easy", "--baselines", "straight,ceres", "-o", out},
                 dir + "/eval.log");
  ASSERT_EQ(e->wait(200s).value_or(-1), 0) << slurp(dir + "/eval.log");
  const Csv csv = read_csv(out + "/nominal/table.csv");
  ASSERT_EQ(csv.rows.size(), 1u);
  for (const char* col : {"ceres planner goal reached [%]", "ceres planner [ms/step]",
                          "straight baseline goal reached [%]", "act [ms/step]"}) {
    EXPECT_NE(csv.get(0, col), "-") << col;
  }
  // A malformed parameters file is refused before anything runs, naming the key.
  std::ofstream(dir + "/bad.yaml") << "u: {gain: 1}\n";
  auto bad =
      start({"train", "--config", cfg, "--run-dir", dir + "/bad", "--set",
             "sim.dynamics=first_order", "--set", "sim.first_order_params=" + dir + "/bad.yaml"},
            dir + "/bad.log");
  EXPECT_NE(bad->wait(60s).value_or(-1), 0);
  EXPECT_NE(slurp(dir + "/bad.log").find("time_constant_s is missing"), std::string::npos)
      << slurp(dir + "/bad.log");
}

// Markdown table rows as cells (header and separator skipped).
std::vector<std::vector<std::string>> markdown_rows(const std::string& md) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(md);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] != '|' || n++ < 2) continue;
    std::vector<std::string> cells;
    std::stringstream ls(line.substr(1));
    std::string cell;
    while (std::getline(ls, cell, '|')) {
      const auto a = cell.find_first_not_of(' '), b = cell.find_last_not_of(' ');
      cells.push_back(a == std::string::npos ? "" : cell.substr(a, b - a + 1));
    }
    rows.push_back(cells);
  }
  return rows;
}

TEST(Training, EvalOfATrainedPolicyWritesEveryOutput) {
  const std::string dir = tmp_dir("eval");
  const std::string cfg = write_config(dir, "eval-" + std::to_string(getpid()), "async", 2);
  const std::string run = dir + "/run";
  auto t = start({"train", "--config", cfg, "--run-dir", run, "--actors", "1"}, dir + "/train.log");
  ASSERT_EQ(t->wait(150s).value_or(-1), 0) << slurp(dir + "/train.log");
  const std::string ck = run + "/checkpoints/latest.ckpt";
  const std::string out = dir + "/eval";
  auto e =
      start({"eval", "--checkpoint", ck, "--episodes", "4", "--layouts", "easy,level2", "--studies",
             "nominal,depth_noise", "--workers", "2", "-o", out, "--json", out + "/r.json"},
            dir + "/eval.log");
  ASSERT_EQ(e->wait(200s).value_or(-1), 0) << slurp(dir + "/eval.log");
  for (const char* f :
       {"report.md", "r.json", "nominal/table.md", "nominal/table.csv", "nominal/results.json",
        "nominal/easy_topdown.png", "nominal/level2_topdown.png", "depth_noise/table.md",
        "depth_noise/easy_topdown.png"}) {
    EXPECT_TRUE(fs::exists(out + "/" + f)) << f;
  }
  // The Markdown table says what the CSV says.
  for (const char* study : {"nominal", "depth_noise"}) {
    const auto md = markdown_rows(slurp(out + "/" + study + "/table.md"));
    const Csv csv = read_csv(out + "/" + study + "/table.csv");
    ASSERT_EQ(md.size(), 2u);
    ASSERT_EQ(csv.rows.size(), 2u);
    for (std::size_t r = 0; r < 2; ++r) EXPECT_EQ(md[r], csv.rows[r]) << study << " row " << r;
    int counted = 0;
    for (const char* col : {"timeouts", "collisions", "out of bounds"})
      counted += std::stoi(csv.get(0, col));
    EXPECT_EQ(counted, 4);  // every episode ends one way
  }
  const std::string js = slurp(out + "/r.json");
  for (const char* key :
       {"\"easy\"", "\"level2\"", "\"episodes\": 4", "\"timeouts\"", "\"collisions\"",
        "\"out_of_bounds\"", "\"timeout_rate\"", "\"goal_reached_rate\""}) {
    EXPECT_NE(js.find(key), std::string::npos) << key;
  }
  EXPECT_NE(slurp(out + "/report.md").find("![nominal easy](nominal/easy_topdown.png)"),
            std::string::npos);

  auto replay =
      start({"eval", "--checkpoint", ck, "--replay", "easy:1", "-o", out}, dir + "/replay.log");
  ASSERT_EQ(replay->wait(60s).value_or(-1), 0) << slurp(dir + "/replay.log");
  EXPECT_TRUE(fs::exists(out + "/replay_easy_1.png"));

  // A checkpoint whose policy blob is another network is refused with the architecture named.
  Sections s = unpack_sections(read_file(ck), ck);
  Sections ppo = unpack_sections(s.at("ppo"), "ppo");
  ppo["policy"] = nets::vae_model_blob(s.at("vae"));
  s["ppo"] = pack_sections(ppo);
  write_file_atomic(dir + "/foreign.ckpt", pack_sections(s));
  auto bad =
      start({"eval", "--checkpoint", dir + "/foreign.ckpt", "--episodes", "1"}, dir + "/bad.log");
  EXPECT_EQ(bad->wait(60s).value_or(-1), 1);
  EXPECT_NE(slurp(dir + "/bad.log").find("expected 'policy/"), std::string::npos)
      << slurp(dir + "/bad.log");
}

// navrl policy-file --edit changes a key of the configuration a policy file carries and keeps
// the rest; eval then flies the file as its configuration says (policy.symmetric), unless
// told otherwise. A key that does not exist or a bad value is refused, naming it.
TEST(Training, PolicyFileEditsItsRunConfigurationAndEvalFliesItSo) {
  const std::string dir = tmp_dir("policyfile");
  const std::string in = std::string(NAVRL_SOURCE_DIR) + "/deploy/models/policy_128x72.ckpt";
  const std::string sym = dir + "/symmetric.ckpt";
  auto p =
      start({"policy-file", in, "-o", sym, "--edit", "policy.symmetric=true"}, dir + "/edit.log");
  ASSERT_EQ(p->wait(60s).value_or(-1), 0) << slurp(dir + "/edit.log");
  const nets::PolicyFile before = nets::read_policy_file(in), after = nets::read_policy_file(sym);
  EXPECT_EQ(after.policy, before.policy);
  EXPECT_EQ(after.trainer, before.trainer);
  EXPECT_EQ(after.counters, before.counters);
  EXPECT_EQ(before.config_yaml.find("symmetric: true"), std::string::npos);
  EXPECT_NE(after.config_yaml.find("symmetric: true"), std::string::npos);
  for (const char* flag : {"", "--no-symmetric"}) {
    const std::string out = dir + "/eval" + flag;
    std::vector<std::string> args{"eval", "--checkpoint", sym, "--episodes",    "2",  "--layouts",
                                  "easy", "--workers",    "1", "--no-baseline", "-o", out};
    if (*flag) args.push_back(flag);
    auto e = start(args, out + ".log");
    ASSERT_EQ(e->wait(120s).value_or(-1), 0) << slurp(out + ".log");
    EXPECT_EQ(slurp(out + "/report.md").find("mu latent; symmetrised") != std::string::npos, !*flag)
        << "eval " << flag;
  }
  for (const auto& [edit, named] : std::vector<std::pair<std::string, std::string>>{
           {"policy.no_such=1", "no_such"}, {"policy.symmetric=maybe", "maybe"}}) {
    auto bad =
        start({"policy-file", in, "-o", dir + "/bad.ckpt", "--edit", edit}, dir + "/bad.log");
    EXPECT_NE(bad->wait(60s).value_or(-1), 0) << edit;
    EXPECT_NE(slurp(dir + "/bad.log").find(named), std::string::npos) << slurp(dir + "/bad.log");
    EXPECT_FALSE(fs::exists(dir + "/bad.ckpt"));
  }
}

}  // namespace
}  // namespace navrl
