// The experience log file: rosbag2 layout, round trip, filters, splitting, and clear errors
// for files that are not logs.
#include "log/experience_log.h"

#include <gtest/gtest.h>
#include <sqlite3.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

namespace navrl::log {
namespace {

namespace fs = std::filesystem;

std::string tmp(const std::string& name) {
  const fs::path d = fs::path(::testing::TempDir()) / ("navrl_log_" + std::to_string(getpid()));
  fs::create_directories(d);
  const fs::path p = d / name;
  fs::remove(p);
  return p.string();
}

std::vector<std::uint8_t> bytes(int n, std::uint8_t v) {
  return std::vector<std::uint8_t>(static_cast<std::size_t>(n), v);
}

// 2 actors x versions 1..5 of experience, one weights message per version.
std::string write_sample_log(const std::string& name) {
  const std::string path = tmp(name);
  LogWriter w(path, "navrl_log: 1\n");
  const auto exp = w.topic("navrl/r/experience", "navrl::msg::ExperienceChunkV2");
  const auto wts = w.topic("navrl/r/weights", "navrl::msg::Weights");
  EXPECT_EQ(w.topic("navrl/r/experience", "navrl::msg::ExperienceChunkV2"), exp);
  std::int64_t t = 1'000'000'000;
  for (int v = 1; v <= 5; ++v) {
    w.write(wts, t, bytes(8, static_cast<std::uint8_t>(v)), {-1, v, -1, -1});
    t += 1'000'000;
    for (int actor = 0; actor < 2; ++actor) {
      for (int k = 0; k < 3; ++k) {
        w.write(exp, t, bytes(16, static_cast<std::uint8_t>(10 * v + actor)), {actor, v, 1, k});
        t += 100'000'000;  // 0.1 s
      }
    }
  }
  return path;
}

TEST(ExperienceLog, RoundTripInTimestampOrderWithTheRosbag2Tables) {
  const std::string path = write_sample_log("roundtrip.db3");
  LogReader r(path);
  ASSERT_EQ(r.topics().size(), 2u);
  EXPECT_EQ(r.topics()[0].name, "navrl/r/experience");
  std::vector<LogMessage> all;
  EXPECT_EQ(r.for_each({}, [&](const LogMessage& m) { return all.push_back(m), true; }), 35u);
  for (std::size_t i = 1; i < all.size(); ++i) {
    EXPECT_LT(all[i - 1].timestamp_ns, all[i].timestamp_ns);
  }
  EXPECT_EQ(all[0].data, bytes(8, 1));
  EXPECT_EQ(all[1].data, bytes(16, 10));
  EXPECT_EQ(all[1].index.sequence_number, 0);
  // The rosbag2 columns, readable with plain SQL.
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_stmt* s = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db,
                               "SELECT serialization_format, offered_qos_profiles FROM topics "
                               "ORDER BY id",
                               -1, &s, nullptr),
            SQLITE_OK);
  ASSERT_EQ(sqlite3_step(s), SQLITE_ROW);
  EXPECT_STREQ(reinterpret_cast<const char*>(sqlite3_column_text(s, 0)), "cdr");
  EXPECT_NE(
      std::string(reinterpret_cast<const char*>(sqlite3_column_text(s, 1))).find("reliability"),
      std::string::npos);
  sqlite3_finalize(s);
  sqlite3_close(db);
  const LogSummary sum = r.summary();
  EXPECT_EQ(sum.messages, 35u);
  EXPECT_EQ(sum.actors, (std::set<std::int64_t>{0, 1}));
  EXPECT_EQ(sum.min_policy_version, 1);
  EXPECT_EQ(sum.max_policy_version, 5);
}

TEST(ExperienceLog, FiltersSelectExactlyTheExpectedMessages) {
  const LogReader r(write_sample_log("filters.db3"));
  auto count = [&](const LogFilter& f) {
    return r.for_each(f, [](const LogMessage&) { return true; });
  };
  LogFilter by_topic;
  by_topic.topic_suffixes = {"weights"};
  EXPECT_EQ(count(by_topic), 5u);
  LogFilter by_actor;
  by_actor.actors = {1};
  EXPECT_EQ(count(by_actor), 15u);  // weights have no actor
  LogFilter by_version;
  by_version.min_policy_version = 2;
  by_version.max_policy_version = 3;
  EXPECT_EQ(count(by_version), 2u * (1 + 6));
  LogFilter actor_and_version = by_version;
  actor_and_version.actors = {0};
  std::vector<LogMessage> got;
  r.for_each(actor_and_version, [&](const LogMessage& m) { return got.push_back(m), true; });
  ASSERT_EQ(got.size(), 6u);
  for (const LogMessage& m : got) {
    EXPECT_EQ(m.index.actor_id, 0);
    EXPECT_TRUE(m.index.policy_version == 2 || m.index.policy_version == 3);
  }
  // Time: version 1 spans [0, 0.601] s after the first message (weights, then 6 chunks).
  LogFilter by_time;
  by_time.to_s = 0.55;
  EXPECT_EQ(count(by_time), 1u + 6u);
  by_time.from_s = 0.0005;
  EXPECT_EQ(count(by_time), 6u);
  // A visitor can stop early.
  EXPECT_EQ(r.for_each({}, [](const LogMessage&) { return false; }), 1u);
}

TEST(ExperienceLog, SplitsBySizeIntoCompleteLogs) {
  const std::string path = tmp("split.db3");
  std::vector<std::string> files;
  {
    LogWriter w(path, "", /*max_bytes=*/4000, /*commit_ms=*/0);
    const auto t = w.topic("navrl/r/depth", "navrl::msg::DepthFrame");
    for (int i = 0; i < 10; ++i) w.write(t, 1000 + i, bytes(1000, 1), {0, 1, 1, i});
    files = w.files();
  }
  ASSERT_GE(files.size(), 2u);
  EXPECT_EQ(fs::path(files[1]).filename(), "split_1.db3");
  std::uint64_t total = 0;
  for (const std::string& f : files) {
    LogReader r(f);
    ASSERT_EQ(r.topics().size(), 1u) << f;  // each split names its topics
    total += r.summary().messages;
  }
  EXPECT_EQ(total, 10u);
}

TEST(ExperienceLog, RefusesToOverwriteAndExplainsFilesThatAreNotLogs) {
  const std::string path = write_sample_log("exists.db3");
  EXPECT_THROW(LogWriter(path, ""), LogError);
  try {
    LogReader r(tmp("missing.db3"));
    FAIL();
  } catch (const LogError& e) {
    EXPECT_NE(std::string(e.what()).find("no file"), std::string::npos);
  }
  const std::string text = tmp("text.db3");
  std::ofstream(text) << "this is not a log\n";
  try {
    LogReader r(text);
    FAIL();
  } catch (const LogError& e) {
    EXPECT_NE(std::string(e.what()).find("not an SQLite file"), std::string::npos) << e.what();
  }
  // Some other SQLite database.
  const std::string other = tmp("other.db3");
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(other.c_str(), &db), SQLITE_OK);
  sqlite3_exec(db, "CREATE TABLE t(x)", nullptr, nullptr, nullptr);
  sqlite3_close(db);
  try {
    LogReader r(other);
    FAIL();
  } catch (const LogError& e) {
    EXPECT_NE(std::string(e.what()).find("has no table 'schema'"), std::string::npos) << e.what();
  }
  // A log cut short: header intact, pages missing.
  const std::string cut = tmp("cut.db3");
  fs::copy_file(path, cut);
  fs::resize_file(cut, 2048);
  EXPECT_THROW(
      {
        LogReader r(cut);
        r.for_each({}, [](const LogMessage&) { return true; });
      },
      LogError);
}

}  // namespace
}  // namespace navrl::log
