// `navrl record` and `navrl replay` as real processes: a recorder SIGKILLed during a
// training run leaves a consistent log that lost at most its last second; replay keeps the
// recorded pace (or goes as fast as it can) and publishes exactly what the filters select.
#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <set>

#include "dds/endpoint.h"
#include "dds/participant.h"
#include "episode_endPubSubTypes.h"
#include "experience_chunkPubSubTypes.h"
#include "log/experience_log.h"
#include "messages/cdr.h"
#include "nets/policy_inference.h"
#include "sim/first_order.h"
#include "sim/observation_layout.h"
#include "support/run_files.h"
#include "weightsPubSubTypes.h"

namespace navrl {
namespace {

using namespace std::chrono_literals;
using namespace testing_support;
namespace fs = std::filesystem;

std::unique_ptr<ChildProcess> navrl(std::vector<std::string> args, const std::string& log) {
  args.insert(args.begin(), NAVRL_BINARY);
  return start_logged(args, log);
}

std::int64_t unix_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// A tiny sync run: 4 envs, 64 steps per iteration; `learner` and `train` are the YAML flow
// maps of those sections, `ppo_extra` more entries of ppo's.
std::string write_sync_config(const std::string& dir, const std::string& run_line,
                              const std::string& learner, const std::string& train,
                              const std::string& ppo_extra = "") {
  const std::string path = dir + "/config.yaml";
  std::ofstream(path) << "run: {" << run_line << "}\n"
                      << "ppo: {mode: sync, steps_per_iteration: 64, minibatch: 32, mini_epochs: 2"
                      << (ppo_extra.empty() ? "" : ", " + ppo_extra) << "}\n"
                      << "actor: {num_envs: 4, depth_every: 8, heartbeat_ms: 200}\n"
                      << "learner: {" << learner << "}\n"
                      << "train: {" << train << "}\n";
  return path;
}

const char* kVaeRounds =
    "vae_every: 2, vae_batch: 4, vae_steps: 1, reservoir_frames: 64, checkpoint_every: 2";

TEST(Record, SigkilledRecorderLeavesAConsistentLogMissingAtMostTheLastSecond) {
  const std::string dir = tmp_dir("record");
  const std::string run_id = "rec-" + std::to_string(getpid());
  const std::string cfg =
      write_sync_config(dir, "run_id: " + run_id + ", run_dir: " + dir + "/run, seed: 3",
                        "vae_every: 0, checkpoint_every: 0", "max_minutes: 2");
  const LogsOnFailure logs{{dir + "/record.log", dir + "/learner.log"}};
  const std::string db = dir + "/run.db3";
  auto rec = navrl({"record", "--config", cfg, "-o", db}, dir + "/record.log");
  auto learner = navrl({"learner", "--config", cfg}, dir + "/learner.log");
  auto actor = navrl({"actor", "--config", cfg, "--id", "0"}, dir + "/actor.log");
  ASSERT_TRUE(
      eventually([&] { return count_in_file(dir + "/record.log", " messages (") >= 2; }, 60s));
  const std::int64_t killed_ns = unix_ns();
  rec->signal(SIGKILL);
  ASSERT_EQ(rec->wait(10s).value_or(-1), 128 + SIGKILL);
  learner->signal(SIGINT);
  EXPECT_EQ(learner->wait(60s).value_or(-1), 0);
  EXPECT_EQ(actor->wait(30s).value_or(-1), 0);

  const log::LogReader r(db);
  const log::LogSummary s = r.summary();
  EXPECT_GT(s.messages, 20u);
  std::map<std::string, std::uint64_t> by_topic;
  for (const auto& t : s.topics) by_topic[log::topic_suffix_of(t.topic.name)] = t.messages;
  EXPECT_GT(by_topic["experience"], 0u);
  EXPECT_GT(by_topic["weights"], 0u);
  EXPECT_GT(by_topic["actor_status"], 0u);  // heartbeats every 200 ms until the kill
  EXPECT_GE(s.last_ns, killed_ns - 1'000'000'000) << "more than the last second was lost";
  // Every stored sample decodes.
  std::uint64_t decoded = 0;
  msg::EpisodeEnd e;
  log::LogFilter episodes;
  episodes.topic_suffixes = {"episode_end"};
  r.for_each(episodes, [&](const log::LogMessage& m) {
    decoded += messages::from_cdr<msg::EpisodeEndPubSubType>(m.data.data(), m.data.size(), e);
    return true;
  });
  EXPECT_EQ(decoded, by_topic["episode_end"]);

  // log info and export on it.
  auto info = navrl({"log", "info", db, "--json", dir + "/info.json"}, dir + "/info.log");
  ASSERT_EQ(info->wait(30s).value_or(-1), 0) << slurp(dir + "/info.log");
  EXPECT_NE(slurp(dir + "/info.log").find("navrl/" + run_id + "/experience"), std::string::npos);
  auto ex = navrl({"log", "export", db, "-o", dir + "/exp.csv", "--topics", "experience"},
                  dir + "/export.log");
  ASSERT_EQ(ex->wait(30s).value_or(-1), 0) << slurp(dir + "/export.log");
  EXPECT_EQ(count_in_file(dir + "/exp.csv", ",experience,"),
            static_cast<int>(by_topic["experience"]));
  auto bad = navrl({"log", "info", dir + "/config.yaml"}, dir + "/bad.log");
  EXPECT_EQ(bad->wait(30s).value_or(-1), 1);
  EXPECT_NE(slurp(dir + "/bad.log").find("not an SQLite file"), std::string::npos)
      << slurp(dir + "/bad.log");
}

// A log of episode ends from actors 0-2 over `span_s`, one every 50 ms.
std::string episode_log(const std::string& dir, const std::string& run_id, double span_s) {
  const std::string path = dir + "/episodes.db3";
  log::LogWriter w(path, "");
  const auto topic = w.topic("navrl/" + run_id + "/episode_end", "navrl::msg::EpisodeEnd");
  const std::int64_t t0 = 1'700'000'000'000'000'000;
  const int n = static_cast<int>(span_s / 0.05) + 1;
  for (int i = 0; i < n; ++i) {
    msg::EpisodeEnd e;
    e.run_id(run_id);
    e.actor_id(static_cast<std::uint32_t>(i % 3));
    e.episode_index(static_cast<std::uint64_t>(i));
    e.policy_version(static_cast<std::uint64_t>(1 + i / 30));
    w.write(topic, t0 + static_cast<std::int64_t>(i) * 50'000'000,
            messages::to_cdr<msg::EpisodeEndPubSubType>(e),
            {e.actor_id(), static_cast<std::int64_t>(e.policy_version()), -1, i});
  }
  return path;
}

// Replays and counts what a reader of the run receives; returns the replay's own timing.
double replay_and_receive(const std::string& dir, const std::string& run_id,
                          const std::vector<std::string>& args, std::vector<msg::EpisodeEnd>* got) {
  RunConfig run;
  run.run_id = run_id;
  DdsConfig dds;
  dds::Participant p(run, dds);
  dds::Reader<msg::EpisodeEndPubSubType> reader(p, dds::TopicKind::kEpisodeEnd);
  std::vector<std::string> argv{"replay", dir + "/episodes.db3"};
  argv.insert(argv.end(), args.begin(), args.end());
  static int call = 0;
  const std::string log = dir + "/replay" + std::to_string(++call) + ".log";
  auto r = navrl(argv, log);
  msg::EpisodeEnd e;
  std::optional<int> rc;
  while (!(rc = r->wait(50ms))) {
    while (reader.take(e)) got->push_back(e);
  }
  reader.wait_for_data(500ms);
  while (reader.take(e)) got->push_back(e);
  EXPECT_EQ(*rc, 0) << slurp(log);
  const std::string out = slurp(log);
  const auto at = out.find(" messages in ");
  return at == std::string::npos ? -1 : std::stod(out.substr(at + 13));
}

TEST(Replay, KeepsTheRecordedPaceOrGoesFlatOut) {
  const std::string dir = tmp_dir("replay_pace");
  const std::string run_id = "pace-" + std::to_string(getpid());
  episode_log(dir, run_id, 10.0);
  std::vector<msg::EpisodeEnd> got;
  const double paced =
      replay_and_receive(dir, run_id, {"--rate", "1", "--wait-readers", "1"}, &got);
  std::cout << "[ measured ] 10 s log at 1x: " << paced << " s" << std::endl;
  EXPECT_NEAR(paced, 10.0, 0.5);
  got.clear();
  const double flat =
      replay_and_receive(dir, run_id, {"--rate", "max", "--wait-readers", "1"}, &got);
  std::cout << "[ measured ] 10 s log at max: " << flat << " s" << std::endl;
  EXPECT_LE(flat, paced / 10);
  EXPECT_EQ(got.size(), 201u);  // every message, also flat out (reliable, KEEP_ALL)
}

TEST(Replay, PublishesExactlyWhatTheFiltersSelect) {
  const std::string dir = tmp_dir("replay_filter");
  const std::string run_id = "filt-" + std::to_string(getpid());
  episode_log(dir, run_id, 3.0);  // 61 episodes, actors i % 3, policy version 1 + i / 30
  std::vector<msg::EpisodeEnd> got;
  replay_and_receive(dir, run_id,
                     {"--rate", "max", "--wait-readers", "1", "--actors", "1", "--versions", "2:"},
                     &got);
  std::vector<std::uint64_t> want, have;
  for (int i = 30; i <= 60; ++i) {
    if (i % 3 == 1) want.push_back(static_cast<std::uint64_t>(i));
  }
  for (const auto& e : got) have.push_back(e.episode_index());
  EXPECT_EQ(have, want);
  // Malformed filter values are refused with the expected form.
  auto bad = navrl({"replay", dir + "/episodes.db3", "--versions", "x"}, dir + "/bad.log");
  EXPECT_EQ(bad->wait(30s).value_or(-1), 1);
  EXPECT_NE(slurp(dir + "/bad.log").find("expected"), std::string::npos) << slurp(dir + "/bad.log");
}

// A sync run recorded, then a fresh learner trained from the log alone: the same seed and
// config give the recorded policy weights bit for bit at every version, and the same
// metrics (timing columns aside).
TEST(Replay, LearnerFromALogReproducesTheRecordedWeights) {
  const std::string dir = tmp_dir("from_log");
  const std::string run_id = "fromlog-" + std::to_string(getpid());
  const std::string cfg =
      write_sync_config(dir, "run_id: " + run_id + ", run_dir: " + dir + "/run, seed: 7",
                        kVaeRounds, "max_minutes: 3, max_iterations: 6");
  const LogsOnFailure logs{{dir + "/record.log", dir + "/learner.log", dir + "/from_log.log"}};
  const std::string db = dir + "/run.db3";
  auto rec = navrl({"record", "--config", cfg, "-o", db}, dir + "/record.log");
  ASSERT_TRUE(
      eventually([&] { return count_in_file(dir + "/record.log", "record: run") > 0; }, 30s));
  auto learner = navrl({"learner", "--config", cfg}, dir + "/learner.log");
  // The whole run takes ~2 s: let the recorder match the learner's writers first (seen to
  // take up to a few seconds for a participant that joins after the recorder's). The
  // actor's first chunk waits for both experience readers, the learner's and the
  // recorder's (actor.wait_readers): a chunk written before a reader matched is lost to it.
  auto recorded = [&](const std::string& suffix) {
    try {
      for (const auto& t : log::LogReader(db).summary().topics) {
        if (log::topic_suffix_of(t.topic.name) == suffix && t.messages > 0) return true;
      }
    } catch (const log::LogError&) {
    }
    return false;
  };
  ASSERT_TRUE(eventually([&] { return recorded("weights") && recorded("control"); }, 30s));
  auto actor = navrl({"actor", "--config", cfg, "--id", "0", "--set", "actor.wait_readers=2"},
                     dir + "/actor.log");
  ASSERT_EQ(learner->wait(120s).value_or(-1), 0);
  EXPECT_EQ(actor->wait(30s).value_or(-1), 0);
  std::this_thread::sleep_for(1s);
  rec->signal(SIGINT);
  ASSERT_EQ(rec->wait(30s).value_or(-1), 0);

  auto again = navrl(
      {"learner", "--config", cfg, "--from-log", db, "--set", "run.run_dir=" + dir + "/again"},
      dir + "/from_log.log");
  ASSERT_EQ(again->wait(120s).value_or(-1), 0);
  EXPECT_NE(slurp(dir + "/from_log.log").find("matched the recorded weights at 6 of 6 versions"),
            std::string::npos);
  const Csv a = read_csv(dir + "/run/metrics.csv"), b = read_csv(dir + "/again/metrics.csv");
  ASSERT_EQ(a.rows.size(), 6u);
  ASSERT_EQ(b.rows.size(), 6u);
  const std::set<std::string> timing = {"wall_s", "env_steps_per_s", "update_s", "iteration_s",
                                        "actors_alive"};
  for (std::size_t row = 0; row < 6; ++row) {
    for (const std::string& col : a.header) {
      if (timing.count(col)) continue;
      EXPECT_EQ(a.get(row, col), b.get(row, col)) << "iteration " << row + 1 << " column " << col;
    }
  }
  EXPECT_EQ(a.get(5, "encoder_version"), b.get(5, "encoder_version"));

  // Another seed: the comparison names the first iteration that differs.
  auto other = navrl({"learner", "--config", cfg, "--from-log", db, "--set", "run.seed=8", "--set",
                      "run.run_dir=" + dir + "/other"},
                     dir + "/other.log");
  ASSERT_EQ(other->wait(120s).value_or(-1), 0);
  EXPECT_NE(slurp(dir + "/other.log").find("after iteration 1 differs from the recorded one"),
            std::string::npos)
      << slurp(dir + "/other.log");
  // The log's depth frames train a VAE too.
  auto vae = navrl(
      {"vae-train", "--config", cfg, "--data", db, "--set", "vae.epochs=1", "-o", dir + "/vae"},
      dir + "/vae.log");
  ASSERT_EQ(vae->wait(120s).value_or(-1), 0) << slurp(dir + "/vae.log");
  EXPECT_NE(slurp(dir + "/vae.log").find("depth frames from the experience log"),
            std::string::npos);
  // A log that lost the first version's chunks (a recorder that matched the actors late)
  // cannot reproduce a sync run: the learner says so instead of waiting for ever.
  const std::string gap = dir + "/gap.db3";
  fs::copy_file(db, gap);
  {
    sqlite3* h = nullptr;
    ASSERT_EQ(sqlite3_open(gap.c_str(), &h), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(h,
                           "DELETE FROM messages WHERE id IN (SELECT m.id FROM messages m JOIN "
                           "topics t ON m.topic_id = t.id JOIN navrl_index i ON i.message_id = "
                           "m.id WHERE t.name LIKE '%/experience' AND i.policy_version = 1)",
                           nullptr, nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(h);
  }
  auto gapped =
      navrl({"learner", "--config", cfg, "--from-log", gap, "--set", "run.run_dir=" + dir + "/gap"},
            dir + "/gap.log");
  EXPECT_EQ(gapped->wait(60s).value_or(-1), 1);
  EXPECT_NE(slurp(dir + "/gap.log").find("no recorded chunk of policy v1 (the next are of v2)"),
            std::string::npos)
      << slurp(dir + "/gap.log");
  // A file that is not a log.
  auto bad = navrl({"learner", "--config", cfg, "--from-log", cfg}, dir + "/bad.log");
  EXPECT_EQ(bad->wait(30s).value_or(-1), 1);
  EXPECT_NE(slurp(dir + "/bad.log").find("not an SQLite file"), std::string::npos);
}

// navrl train --record of a 6-iteration run in `dir`, then a fresh learner trained from the
// log alone: it must match the recorded weights at every version. The log's path.
std::string train_recorded_and_reproduce(const std::string& dir, const std::string& cfg) {
  const LogsOnFailure logs{{dir + "/train.log", dir + "/run/logs/learner.log", dir + "/again.log"}};
  auto train =
      navrl({"train", "--config", cfg, "--run-dir", dir + "/run", "--actors", "1", "--record"},
            dir + "/train.log");
  EXPECT_EQ(train->wait(150s).value_or(-1), 0);
  const std::string db = dir + "/run/experience.db3";
  EXPECT_TRUE(fs::exists(db)) << slurp(dir + "/train.log");
  auto again = navrl(
      {"learner", "--config", cfg, "--from-log", db, "--set", "run.run_dir=" + dir + "/again"},
      dir + "/again.log");
  EXPECT_EQ(again->wait(120s).value_or(-1), 0);
  EXPECT_NE(slurp(dir + "/again.log").find("matched the recorded weights at 6 of 6 versions"),
            std::string::npos);
  return db;
}

// navrl train --record: the learner records in a thread; the log reproduces the run.
TEST(Record, TrainRecordsInsideTheLearnerAndTheLogReproducesTheRun) {
  const std::string dir = tmp_dir("train_record");
  const std::string cfg =
      write_sync_config(dir, "run_id: trrec-" + std::to_string(getpid()) + ", seed: 3", kVaeRounds,
                        "max_iterations: 6");
  const std::string db = train_recorded_and_reproduce(dir, cfg);
  ASSERT_FALSE(::testing::Test::HasFailure());

  // The same log identifies the drone's closed-loop response (navrl sysid), in the file
  // that sim.dynamics=first_order reads.
  auto id = navrl({"sysid", db, "-o", dir + "/params.yaml"}, dir + "/sysid.log");
  ASSERT_EQ(id->wait(60s).value_or(-1), 0) << slurp(dir + "/sysid.log");
  const sim::FirstOrderParams p = sim::read_first_order_params(dir + "/params.yaml");
  EXPECT_GT(p.u.gain, 0.5);  // the rigid body follows its commands
  EXPECT_LT(p.u.gain, 1.5);
  EXPECT_TRUE(fs::exists(dir + "/params.png"));
  EXPECT_NE(slurp(dir + "/sysid.log").find("segments from " + db), std::string::npos);
}

// Replays each chunk of a recorded GRU run from its start state with the policy version
// that acted, and expects the recorded action means and, after the last step (with the state
// zeroed for every env whose episode ended), exactly the next chunk's start state. With the
// mirror loss (obs_dim 141) the same holds for the second stream, the policy run on the
// mirror images [M s | z_m] from the state h_m stored after h. With policy.symmetric the
// actors acted with the mean of both streams, (mu + S mu_m) / 2.
void expect_states_carried(const std::string& db, bool mirror, bool symmetric = false) {
  const log::LogReader reader(db);
  std::map<std::int64_t, std::string> suffix;
  for (const log::TopicInfo& t : reader.topics()) suffix[t.id] = log::topic_suffix_of(t.name);
  std::map<std::uint64_t, std::vector<std::uint8_t>> policy;  // by version
  std::map<std::uint64_t, msg::ExperienceChunkV2> chunks;     // by sequence number
  reader.for_each({}, [&](const log::LogMessage& m) {
    if (suffix[m.topic_id] == "weights") {
      msg::Weights w;
      EXPECT_TRUE(messages::from_cdr<msg::WeightsPubSubType>(m.data.data(), m.data.size(), w));
      if (w.kind() == msg::POLICY) policy[w.version()] = w.blob();
    } else if (suffix[m.topic_id] == "experience") {
      msg::ExperienceChunkV2 c;
      EXPECT_TRUE(
          messages::from_cdr<msg::ExperienceChunkV2PubSubType>(m.data.data(), m.data.size(), c));
      chunks[c.sequence_number()] = std::move(c);
    }
    return true;
  });
  ASSERT_GE(chunks.size(), 6u);
  const std::size_t H = 16, B = 4, T = 8;
  const std::size_t D = mirror ? kMirrorChunkObsDim : kObsDim, streams = mirror ? 2 : 1;
  EXPECT_EQ(chunks.begin()->second.rnn_state(), std::vector<float>(streams * B * H, 0.f));
  int pairs = 0, resets = 0;
  double max_state_error = 0, max_mean_error = 0, max_plain_gap = 0;
  for (auto it = chunks.begin(); std::next(it) != chunks.end(); ++it) {
    const msg::ExperienceChunkV2& c = it->second;
    const msg::ExperienceChunkV2& next = std::next(it)->second;
    if (next.sequence_number() != c.sequence_number() + 1) continue;
    ASSERT_EQ(c.rnn_units(), H);
    ASSERT_EQ(c.obs_dim(), D);
    ASSERT_EQ(c.rnn_state().size(), streams * B * H);
    ASSERT_TRUE(policy.count(c.policy_version())) << "policy v" << c.policy_version();
    nets::PolicyInference p(policy.at(c.policy_version()));
    std::vector<float> means[2];  // [T][B][3] of each stream
    for (std::size_t stream = 0; stream < streams; ++stream) {
      const auto first = c.rnn_state().begin() + static_cast<long>(stream * B * H);
      std::vector<float> h(first, first + static_cast<long>(B * H)), mean(B * 3), value(B);
      std::vector<float> obs(B * kObsDim);
      for (std::size_t t = 0; t < T; ++t) {
        for (std::size_t b = 0; b < B; ++b) {
          const float* row = c.obs().data() + (t * B + b) * D;
          float* o = obs.data() + b * kObsDim;
          if (stream == 0) {
            std::copy_n(row, kObsDim, o);
          } else {
            mirror_states(row, 1, o);
            std::copy_n(row + kObsDim, kLatentDim, o + kStateDim);
          }
        }
        p.act(obs.data(), static_cast<int>(B), mean.data(), value.data(), h.data());
        means[stream].insert(means[stream].end(), mean.begin(), mean.end());
        for (std::size_t b = 0; b < B; ++b) {
          if (c.terminated()[t * B + b] || c.truncated()[t * B + b]) {
            std::fill_n(h.begin() + static_cast<long>(b * H), H, 0.f);
            ++resets;
          }
        }
      }
      for (std::size_t i = 0; i < B * H; ++i) {
        max_state_error = std::max(max_state_error,
                                   double(std::abs(h[i] - next.rnn_state()[stream * B * H + i])));
      }
    }
    std::vector<float> acted = means[0];
    if (symmetric) symmetrise_actions(acted.data(), means[1].data(), static_cast<int>(T * B));
    for (std::size_t i = 0; i < T * B * 3; ++i) {
      max_mean_error = std::max(max_mean_error, double(std::abs(acted[i] - c.action_mean()[i])));
      // The symmetrised policy is not the policy itself: the test can tell them apart.
      if (symmetric)
        max_plain_gap = std::max(max_plain_gap, double(std::abs(means[0][i] - acted[i])));
    }
    ++pairs;
  }
  EXPECT_GE(pairs, 5);
  EXPECT_GT(resets, 0);  // 11-step episodes in 8-step chunks: ends inside chunks
  EXPECT_LT(max_mean_error, 1e-5);
  EXPECT_LT(max_state_error, 1e-5);
  if (symmetric) EXPECT_GT(max_plain_gap, 1e-4);
}

// A recorded GRU run in an empty room whose episodes time out after 11 steps (ends fall
// inside 8-step chunks), with `ppo_extra` entries of ppo's and `policy_extra` of policy's;
// returns the log.
std::string record_gru_run(const std::string& name, const std::string& ppo_extra,
                           const std::string& policy_extra = "") {
  const std::string dir = tmp_dir(name);
  const std::string cfg =
      write_sync_config(dir, "run_id: " + name + "-" + std::to_string(getpid()) + ", seed: 5",
                        kVaeRounds, "max_iterations: 6", ppo_extra);
  std::ofstream(dir + "/room.yaml") << "name: room\nsize: [10, 6]\nheight: 3.0\nmax_steps: 11\n"
                                    << "spawn: {position: [-3, 0, 1.5], yaw: 0}\n"
                                    << "goal: [3, 0, 1.5]\nobstacles: []\n";
  std::ofstream(cfg, std::ios::app) << "policy: {recurrent: gru, rnn_units: 16"
                                    << (policy_extra.empty() ? "" : ", " + policy_extra) << "}\n"
                                    << "sim: {layout: " << dir << "/room.yaml}\n";
  return train_recorded_and_reproduce(dir, cfg);
}

// A GRU policy (policy.recurrent: gru) trained by navrl train --record: the log reproduces
// the run (recurrent PPO is deterministic from the chunks' start states), and the chunks
// show the actor's state handling (expect_states_carried).
TEST(Record, GruPolicyStateIsCarriedAcrossChunksResetAtEpisodeEndsAndReplayed) {
  const std::string db = record_gru_run("grurec", "");
  ASSERT_FALSE(::testing::Test::HasFailure());
  expect_states_carried(db, false);
}

// With the mirror loss (ppo.mirror_coef) the actor also carries the policy's state on the
// mirror images, and the chunks hold both states.
TEST(Record, GruMirrorStreamStateIsCarriedBesideThePolicyState) {
  const std::string db = record_gru_run("grumir", "mirror_coef: 0.1");
  ASSERT_FALSE(::testing::Test::HasFailure());
  expect_states_carried(db, true);
}

// The symmetrised policy (policy.symmetric): the actors act with the mean of the policy on
// each observation and, mirrored back, on its mirror image, carrying both streams' states;
// the learner trains that policy from the chunks and the log reproduces the run.
TEST(Record, SymmetricGruActsWithTheMeanOfBothStreams) {
  const std::string db = record_gru_run("grusym", "", "symmetric: true");
  ASSERT_FALSE(::testing::Test::HasFailure());
  expect_states_carried(db, true, true);
}

}  // namespace
}  // namespace navrl
