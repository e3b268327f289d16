// Training across hosts, and the faults of issue #8, on one machine: each "host" is a
// network namespace with its own address on a bridge (tests/multihost/netns_lab.sh), the
// processes are the real navrl binary and Fast DDS' fast-discovery-server, and the DDS
// profile is the multihost one (UDPv4 + discovery server; no shared memory, which would
// cross the namespaces). Needs root for `ip netns`; skipped with the reason otherwise.
//
// Every fault test prints a "[ measured ]" line with its recovery time.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>

#include "support/run_files.h"

namespace navrl {
namespace {

using namespace std::chrono_literals;
using namespace testing_support;
using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

const std::string kLab = std::string(NAVRL_SOURCE_DIR) + "/tests/multihost/netns_lab.sh";

// Output and exit status of a shell command.
std::pair<int, std::string> shell(const std::string& cmd) {
  std::string out;
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return {-1, "popen failed"};
  std::array<char, 256> buf{};
  while (fgets(buf.data(), buf.size(), p)) out += buf.data();
  const int rc = pclose(p);
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, out};
}

std::string ip_binary() {
  for (const char* p : {"/usr/sbin/ip", "/sbin/ip", "/usr/bin/ip", "/bin/ip"}) {
    if (access(p, X_OK) == 0) return p;
  }
  return "ip";
}

// The namespaces of one test; removed (with every process in them) when it ends.
class NetnsLab {
 public:
  explicit NetnsLab(std::map<std::string, std::string> hosts)
      : tag_(std::to_string(getpid() % 100000)), hosts_(std::move(hosts)) {
    std::string cmd = "bash " + kLab + " down " + tag_ + "; bash " + kLab + " up " + tag_;
    for (const auto& [name, addr] : hosts_) cmd += " " + name + "=" + addr;
    const auto [rc, out] = shell(cmd);
    if (rc != 0) throw std::runtime_error("netns lab up failed: " + out);
  }
  ~NetnsLab() { shell("bash " + kLab + " down " + tag_); }
  NetnsLab(const NetnsLab&) = delete;
  NetnsLab& operator=(const NetnsLab&) = delete;

  // Empty when namespaces can be made here, else why not.
  static std::string unavailable() {
    const auto [rc, out] = shell("bash " + kLab + " check");
    return rc == 0 ? "" : out;
  }

  const std::string& addr(const std::string& host) const { return hosts_.at(host); }

  // argv run inside `host`'s namespace (`ip netns exec` execs it: the pid is the program's).
  std::vector<std::string> on(const std::string& host, std::vector<std::string> argv) const {
    std::vector<std::string> full{ip_binary(), "netns", "exec", "nv" + tag_ + "-" + host};
    full.insert(full.end(), argv.begin(), argv.end());
    return full;
  }

  void set_link(const std::string& host, bool up) const {
    const auto [rc, out] =
        shell("bash " + kLab + " link " + tag_ + " " + host + (up ? " up" : " down"));
    if (rc != 0) throw std::runtime_error("netns lab link failed: " + out);
  }

 private:
  std::string tag_;
  std::map<std::string, std::string> hosts_;
};

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

void measured(const std::string& what, double seconds) {
  std::cout << "[ measured ] " << what << ": " << seconds << " s" << std::endl;
}

// A learner host, a discovery-server host and two actor hosts.
class MultiHost : public ::testing::Test {
 protected:
  void SetUp() override {
    if (const std::string why = NetnsLab::unavailable(); !why.empty()) {
      GTEST_SKIP() << "network namespaces unavailable: " << why;
    }
    lab_ = std::make_unique<NetnsLab>(std::map<std::string, std::string>{{"learner", "10.77.0.1"},
                                                                         {"disc", "10.77.0.2"},
                                                                         {"a1", "10.77.0.11"},
                                                                         {"a2", "10.77.0.12"}});
    const std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    dir_ = tmp_dir("mh_" + name);
    run_ = dir_ + "/run";
    config_ = dir_ + "/config.yaml";
    std::ofstream f(config_);
    f << "run: {run_id: mh-" << getpid() << ", run_dir: " << run_ << ", seed: 5}\n"
      << "dds: {profile: multihost, discovery: \"" << lab_->addr("disc") << ":11811\"}\n"
      << "ppo: {mode: async, steps_per_iteration: 64, minibatch: 32, mini_epochs: 2}\n"
      << "actor: {num_envs: 4, depth_every: 8, heartbeat_ms: 200}\n"
      << "learner: {vae_every: 4, vae_batch: 4, vae_steps: 1, reservoir_frames: 64,\n"
      << "          checkpoint_every: 2, actor_timeout_s: 1.5}\n"
      << "train: {max_minutes: 4}\n";
    f.close();
    start_discovery();
  }

  // With a backup file (-b) in the discovery host's "disk", so a restart resumes its
  // state: clients that know the server (same GUID) do not register again.
  void start_discovery() {
    fs::create_directories(dir_ + "/discovery");
    discovery_ = start_logged(
        lab_->on("disc", {"/bin/sh", "-c",
                          "cd '" + dir_ + "/discovery' && exec fast-discovery-server -i 0 -l " +
                              lab_->addr("disc") + " -p 11811 -b"}),
        dir_ + "/discovery.log");
  }

  std::unique_ptr<ChildProcess> navrl(const std::string& host, std::vector<std::string> args,
                                      const std::string& log) {
    std::vector<std::string> argv{NAVRL_BINARY};
    argv.insert(argv.end(), args.begin(), args.end());
    argv.insert(argv.end(), {"--config", config_});
    return start_logged(lab_->on(host, argv), dir_ + "/" + log);
  }

  std::unique_ptr<ChildProcess> actor(const std::string& host, int id) {
    return navrl(host, {"actor", "--id", std::to_string(id)},
                 "actor" + std::to_string(id) + ".log");
  }

  Csv metrics() const { return read_csv(run_ + "/metrics.csv"); }
  std::size_t rows() const { return metrics().rows.size(); }
  std::string learner_log() const { return dir_ + "/learner.log"; }

  // Iterations keep coming: `n` more rows within `timeout`.
  bool iterates(std::size_t n, std::chrono::milliseconds timeout) const {
    const std::size_t at = rows();
    return eventually([&] { return rows() >= at + n; }, timeout);
  }

  bool contributing(int id, int times, std::chrono::milliseconds timeout) const {
    const std::string line = "actor " + std::to_string(id) + " contributing";
    return eventually([&] { return count_in_file(learner_log(), line) >= times; }, timeout);
  }

  // Largest gap between consecutive iterations (wall_s) from row `from` on.
  double max_gap_s(std::size_t from) const {
    const Csv c = metrics();
    double gap = 0;
    for (std::size_t r = std::max<std::size_t>(from, 1); r < c.rows.size(); ++r) {
      gap = std::max(gap, std::stod(c.get(r, "wall_s")) - std::stod(c.get(r - 1, "wall_s")));
    }
    return gap;
  }

  // Both actors contributing, a few iterations done.
  void train_with_two_actors() {
    learner_ = navrl("learner", {"learner"}, "learner.log");
    a1_ = actor("a1", 1);
    a2_ = actor("a2", 2);
    ASSERT_TRUE(contributing(1, 1, 60s));
    ASSERT_TRUE(contributing(2, 1, 60s));
    ASSERT_TRUE(eventually([&] { return rows() >= 4; }, 60s));
  }

  void stop_all() {
    learner_->signal(SIGINT);
    EXPECT_EQ(learner_->wait(60s).value_or(-1), 0);
    for (auto* a : {&a1_, &a2_}) {
      if (*a && (*a)->running()) {
        EXPECT_EQ((*a)->wait(30s).value_or(-1), 0);  // the learner's STOP ends them
      }
    }
  }

  std::unique_ptr<NetnsLab> lab_;
  std::string dir_, run_, config_;
  std::unique_ptr<ChildProcess> discovery_, learner_, a1_, a2_;

  void TearDown() override {
    if (dir_.empty()) return;
    LogsOnFailure logs{{learner_log(), dir_ + "/learner2.log", dir_ + "/actor1.log",
                        dir_ + "/actor2.log", dir_ + "/actor3.log", dir_ + "/actor4.log",
                        dir_ + "/discovery.log"}};
  }
};

TEST_F(MultiHost, TrainsAcrossFourHosts) {
  train_with_two_actors();
  ASSERT_TRUE(iterates(4, 60s));
  EXPECT_EQ(metrics().last("actors_alive"), "2");
  stop_all();
  EXPECT_EQ(metrics().last("dropped_malformed"), "0");
}

// DDS Security across hosts: the learner and two actors authenticate with the identities of
// `navrl security init` and discover each other by multicast (Fast DDS 2.9's discovery
// server cannot relay secured participants, so a secured run does not use it).
TEST_F(MultiHost, SecuredRunAcrossHostsTrains) {
  const std::string certs = dir_ + "/certs";
  auto init = start_logged({NAVRL_BINARY, "security", "init", "--out", certs, "--actors", "3"},
                           dir_ + "/init.log");
  ASSERT_EQ(init->wait(60s).value_or(-1), 0) << slurp(dir_ + "/init.log");
  const std::string cfg = dir_ + "/secured.yaml";
  {
    std::ifstream in(config_);
    std::string text((std::istreambuf_iterator<char>(in)), {});
    const auto at = text.find("dds: {");
    const auto end = text.find('\n', at);
    text.replace(at, end - at, "dds: {profile: local, security: \"" + certs + "\"}");
    std::ofstream(cfg) << text;
  }
  auto secured = [&](const std::string& host, std::vector<std::string> args,
                     const std::string& log) {
    std::vector<std::string> argv{NAVRL_BINARY};
    argv.insert(argv.end(), args.begin(), args.end());
    argv.insert(argv.end(), {"--config", cfg});
    return start_logged(lab_->on(host, argv), dir_ + "/" + log);
  };
  learner_ = secured("learner", {"learner"}, "learner.log");
  a1_ = secured("a1", {"actor", "--id", "1"}, "actor1.log");
  a2_ = secured("a2", {"actor", "--id", "2"}, "actor2.log");
  ASSERT_TRUE(contributing(1, 1, 90s));
  ASSERT_TRUE(contributing(2, 1, 90s));
  ASSERT_TRUE(eventually([&] { return rows() >= 4; }, 90s));
  EXPECT_NE(slurp(learner_log()).find("DDS Security as 'learner'"), std::string::npos);
  EXPECT_NE(slurp(dir_ + "/actor1.log").find("DDS Security as 'actor_1'"), std::string::npos);
  stop_all();
}

TEST_F(MultiHost, ActorLinkDownTenSecondsThenBack) {
  train_with_two_actors();
  const std::size_t before = rows();
  lab_->set_link("a1", false);
  const auto down = Clock::now();
  // The learner goes on with actor 2 and notices actor 1 is gone.
  EXPECT_TRUE(eventually([&] { return metrics().last("actors_alive") == "1"; }, 8s));
  std::this_thread::sleep_until(down + 10s);
  EXPECT_GE(rows(), before + 3) << "the learner stalled while actor 1's link was down";
  lab_->set_link("a1", true);
  const auto up = Clock::now();
  ASSERT_TRUE(contributing(1, 2, 30s))
      << "actor 1 did not contribute again after its link came back";
  measured("link down 10 s: actor 1 contributing again after the link came up", seconds_since(up));
  ASSERT_TRUE(iterates(2, 30s));
  // Never a stall longer than the configured actor timeout (plus an iteration).
  EXPECT_LT(max_gap_s(before), 1.5 + 2.0);
  measured("link down 10 s: longest gap between learner iterations", max_gap_s(before));
  EXPECT_EQ(metrics().last("actors_alive"), "2");
  stop_all();
}

TEST_F(MultiHost, ActorKilledAndAReplacementJoins) {
  train_with_two_actors();
  a1_->signal(SIGKILL);
  ASSERT_EQ(a1_->wait(10s).value_or(-1), 128 + SIGKILL);
  const std::size_t at_kill = rows();
  ASSERT_TRUE(iterates(3, 30s)) << "the learner stalled after actor 1 was killed";
  EXPECT_LT(max_gap_s(at_kill), 1.5 + 2.0);
  const int version_now = std::stoi(metrics().last("policy_version"));
  const auto started = Clock::now();
  a1_ = actor("a1", 3);
  ASSERT_TRUE(eventually(
      [&] { return count_in_file(dir_ + "/actor3.log", "running with policy v") > 0; }, 30s));
  measured("replacement actor: current weights after start", seconds_since(started));
  const std::string log3 = slurp(dir_ + "/actor3.log");
  EXPECT_GE(std::stoi(log3.substr(log3.find("running with policy v") + 21)), version_now);
  ASSERT_TRUE(contributing(3, 1, 30s));
  measured("replacement actor: contributing after start", seconds_since(started));
  stop_all();
}

TEST_F(MultiHost, LearnerKilledAndResumedActorsStay) {
  train_with_two_actors();
  ASSERT_TRUE(eventually([&] { return rows() >= 6; }, 60s));
  learner_->signal(SIGKILL);
  ASSERT_EQ(learner_->wait(10s).value_or(-1), 128 + SIGKILL);
  const Csv before = metrics();
  const int version_before = std::stoi(before.last("policy_version"));
  std::this_thread::sleep_for(3s);
  ASSERT_TRUE(a1_->running() && a2_->running()) << "actors must outlive the learner";
  const auto restarted = Clock::now();
  learner_ = navrl("learner", {"learner", "--resume"}, "learner2.log");
  const std::string log2 = dir_ + "/learner2.log";
  ASSERT_TRUE(eventually([&] { return count_in_file(log2, "resumed from") > 0; }, 30s))
      << slurp(log2);
  const std::string text = slurp(log2);
  const int ckpt_iteration = std::stoi(text.substr(text.find(" at iteration ") + 14));
  // The checkpoint is at most checkpoint_every (2) iterations old.
  EXPECT_GE(ckpt_iteration, static_cast<int>(before.rows.size()) - 2);
  ASSERT_TRUE(eventually([&] { return rows() > static_cast<std::size_t>(ckpt_iteration); }, 30s))
      << slurp(log2);
  measured("learner SIGKILL + --resume: first iteration after the restart",
           seconds_since(restarted));
  ASSERT_TRUE(eventually(
      [&] {
        return count_in_file(log2, "actor 1 contributing") > 0 &&
               count_in_file(log2, "actor 2 contributing") > 0;
      },
      30s));
  measured("learner SIGKILL + --resume: both actors contributing", seconds_since(restarted));
  EXPECT_TRUE(a1_->running() && a2_->running());
  // Rows are written before their checkpoint, so the killed learner may have got up to
  // checkpoint_every iterations past it: wait until the resumed one is past them too.
  ASSERT_TRUE(eventually([&] { return rows() > before.rows.size(); }, 30s)) << slurp(log2);
  // The checkpointed iterations stay, numbered without gaps; versions only go up.
  const Csv after = metrics();
  for (std::size_t r = 0; r < after.rows.size(); ++r) {
    ASSERT_EQ(after.get(r, "iteration"), std::to_string(r + 1));
  }
  for (std::size_t r = 0; r < static_cast<std::size_t>(ckpt_iteration); ++r) {
    EXPECT_EQ(after.get(r, "env_steps"), before.get(r, "env_steps"));
  }
  EXPECT_GT(std::stoi(after.last("policy_version")), version_before);
  learner_->signal(SIGINT);
  EXPECT_EQ(learner_->wait(60s).value_or(-1), 0) << slurp(log2);
  EXPECT_EQ(a1_->wait(30s).value_or(-1), 0);
  EXPECT_EQ(a2_->wait(30s).value_or(-1), 0);
}

TEST_F(MultiHost, DiscoveryServerRestarts) {
  train_with_two_actors();
  discovery_->signal(SIGKILL);
  ASSERT_EQ(discovery_->wait(10s).value_or(-1), 128 + SIGKILL);
  // Matched participants talk peer to peer: training goes on without the server.
  const std::size_t at_kill = rows();
  ASSERT_TRUE(iterates(3, 30s));
  std::this_thread::sleep_for(5s);
  EXPECT_EQ(metrics().last("actors_alive"), "2");
  EXPECT_LT(max_gap_s(at_kill), 1.5 + 2.0);
  const auto restarted = Clock::now();
  start_discovery();
  // A participant that joins after the restart finds everyone through the new server.
  auto a4 = actor("a2", 4);
  ASSERT_TRUE(contributing(4, 1, 45s)) << slurp(dir_ + "/actor4.log");
  measured("discovery server restart: new actor contributing", seconds_since(restarted));
  ASSERT_TRUE(eventually([&] { return metrics().last("actors_alive") == "3"; }, 20s));
  stop_all();
  EXPECT_EQ(a4->wait(30s).value_or(-1), 0);
}

}  // namespace
}  // namespace navrl
