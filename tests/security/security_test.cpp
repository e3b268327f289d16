// DDS Security (common/dds/security.h): `navrl security init` output, the checks that name a
// bad identity, and real processes: a secured `navrl train` trains; a participant without
// certificates reads nothing of it and cannot stop it; an actor's identity cannot publish
// weights or control.
#include "dds/security.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstddef>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <thread>

#include "controlPubSubTypes.h"
#include "dds/endpoint.h"
#include "dds/participant.h"
#include "episode_endPubSubTypes.h"
#include "support/run_files.h"
#include "util/subprocess.h"
#include "weightsPubSubTypes.h"

namespace navrl {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using namespace testing_support;

std::string init_dir(const std::string& name, dds::SecurityInitOptions o = {}) {
  const std::string dir = tmp_dir(name);
  o.out_dir = dir + "/sec";
  o.actors = 1;
  dds::init_security(o);
  return o.out_dir;
}

std::string error_of(const std::string& dir, const std::string& identity) {
  eprosima::fastdds::dds::DomainParticipantQos qos;
  try {
    dds::apply_security(qos, dir, identity);
  } catch (const dds::SecurityError& e) {
    return e.what();
  }
  return "no error";
}

TEST(SecurityInit, WritesEveryRoleAndTheChecksNameWhatIsWrong) {
  const std::string sec = init_dir("secinit");
  for (const char* f :
       {"ca_cert.pem", "ca_key.pem", "governance.xml", "governance.smime", "learner/cert.pem",
        "learner/key.pem", "learner/permissions.smime", "actor/cert.pem", "actor_0/cert.pem",
        "recorder/permissions.xml", "monitor/permissions.smime"}) {
    EXPECT_TRUE(fs::is_regular_file(sec + "/" + f)) << f;
  }
  struct stat st {};
  ASSERT_EQ(::stat((sec + "/learner/key.pem").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  // The governance refuses strangers and encrypts; actors may not publish weights.
  const std::string gov = slurp(sec + "/governance.xml");
  EXPECT_NE(gov.find("<allow_unauthenticated_participants>false"), std::string::npos);
  EXPECT_NE(gov.find("<data_protection_kind>ENCRYPT"), std::string::npos);
  const std::string actor = slurp(sec + "/actor_0/permissions.xml");
  const auto from = actor.find("<publish>");
  const std::string publish = actor.substr(from, actor.find("</publish>") - from);
  EXPECT_EQ(publish.find("weights"), std::string::npos);
  EXPECT_NE(publish.find("navrl/*/experience"), std::string::npos);
  EXPECT_EQ(slurp(sec + "/recorder/permissions.xml").find("<publish>"), std::string::npos);

  eprosima::fastdds::dds::DomainParticipantQos qos;
  dds::apply_security(qos, sec, "learner");
  int sec_properties = 0;
  for (const auto& prop : qos.properties().properties())
    sec_properties += prop.name().rfind("dds.sec.", 0) == 0;
  EXPECT_EQ(sec_properties, 9);
  EXPECT_EQ(dds::security_identity(sec, "", "actor_0"), "actor_0");
  EXPECT_EQ(dds::security_identity(sec, "", "actor_5"), "actor");  // the shared identity
  EXPECT_EQ(dds::security_identity(sec, "monitor", "learner"), "monitor");

  EXPECT_NE(error_of(sec, "pilot").find("has no identity 'pilot'"), std::string::npos);
  // A certificate of another CA.
  const std::string other = init_dir("secinit_other");
  fs::copy_file(other + "/learner/cert.pem", sec + "/actor/cert.pem",
                fs::copy_options::overwrite_existing);
  EXPECT_NE(error_of(sec, "actor").find("was not issued by this directory's CA"), std::string::npos)
      << error_of(sec, "actor");
  // Permissions signed by another CA.
  fs::copy_file(other + "/monitor/permissions.smime", sec + "/monitor/permissions.smime",
                fs::copy_options::overwrite_existing);
  EXPECT_NE(error_of(sec, "monitor").find("is not signed by this directory's CA"),
            std::string::npos)
      << error_of(sec, "monitor");
  fs::remove(sec + "/recorder/key.pem");
  EXPECT_NE(error_of(sec, "recorder").find("private key"), std::string::npos);
  EXPECT_NE(error_of(sec, "recorder").find("is missing"), std::string::npos);
  // Expired: identities made two years ago, valid for a day.
  dds::SecurityInitOptions old;
  old.now = static_cast<std::int64_t>(std::time(nullptr)) - 2 * 365 * 86400;
  old.days = 1;
  const std::string expired = init_dir("secinit_expired", old);
  EXPECT_NE(error_of(expired, "learner").find("has expired"), std::string::npos)
      << error_of(expired, "learner");
  // An existing directory is not overwritten by accident.
  dds::SecurityInitOptions again;
  again.out_dir = sec;
  EXPECT_THROW(dds::init_security(again), dds::SecurityError);
}

TEST(SecurityInit, AnActorIdentityCannotPublishWeightsOrControl) {
  const std::string sec = init_dir("secrole");
  RunConfig run;
  run.run_id = "secrole-" + std::to_string(getpid());
  DdsConfig dds;
  dds.security = sec;
  dds::Participant actor(run, dds, "actor_0");
  EXPECT_EQ(actor.security_identity(), "actor_0");
  try {
    dds::Writer<msg::WeightsPubSubType> w(actor, dds::TopicKind::kWeights);
    ADD_FAILURE() << "an actor identity created a weights writer";
  } catch (const dds::DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("identity 'actor_0' is not allowed to publish"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(dds::Writer<msg::ControlPubSubType>(actor, dds::TopicKind::kControl), dds::DdsError);
  // What it is allowed: read weights and control, write experience.
  EXPECT_NO_THROW(dds::Reader<msg::WeightsPubSubType>(actor, dds::TopicKind::kWeights));
  EXPECT_NO_THROW(dds::Writer<msg::EpisodeEndPubSubType>(actor, dds::TopicKind::kEpisodeEnd));
  // The recorder reads everything and writes nothing.
  dds::Participant recorder(run, dds, "recorder");
  EXPECT_THROW(dds::Writer<msg::EpisodeEndPubSubType>(recorder, dds::TopicKind::kEpisodeEnd),
               dds::DdsError);
}

// A tiny secured run (as training_test's write_config).
std::string write_config(const std::string& dir, const std::string& run_id, int iterations) {
  const std::string path = dir + "/config.yaml";
  std::ofstream f(path);
  f << "run: {run_id: " << run_id << ", run_dir: " << dir << "/run, seed: 3}\n"
    << "ppo: {mode: async, steps_per_iteration: 64, minibatch: 32, mini_epochs: 2}\n"
    << "actor: {num_envs: 4, depth_every: 8, heartbeat_ms: 200}\n"
    << "learner: {vae_every: 2, vae_batch: 4, vae_steps: 1, reservoir_frames: 64,\n"
    << "          checkpoint_every: 2, actor_timeout_s: 3, validate_every: 0}\n"
    << "train: {max_minutes: 3, max_iterations: " << iterations << "}\n";
  return path;
}

TEST(SecuredRun, TrainsWhileAStrangerReadsNothingAndCannotStopIt) {
  const std::string dir = tmp_dir("secrun");
  const std::string sec = init_dir("secrun_certs");
  const std::string run_id = "secrun-" + std::to_string(getpid());
  // Long enough for the monitor's authentication handshakes: at 8 iterations (~3 s of
  // training) the monitor saw no episode end in 1 of 6 runs on the Zen 5 (and once in CI).
  constexpr int kIterations = 40;
  const std::string cfg = write_config(dir, run_id, kIterations);
  const LogsOnFailure logs{
      {dir + "/train.log", dir + "/run/logs/learner.log", dir + "/run/logs/actor_0.log"}};

  // Both participants exist before the run starts, so discovery and the handshakes begin
  // with the run's first participant.
  RunConfig run;
  run.run_id = run_id;
  DdsConfig plain;  // no certificates
  dds::Participant stranger(run, plain);
  dds::Reader<msg::EpisodeEndPubSubType> stranger_ends(stranger, dds::TopicKind::kEpisodeEnd);
  dds::Writer<msg::ControlPubSubType> stranger_control(stranger, dds::TopicKind::kControl);
  DdsConfig secured;
  secured.security = sec;
  dds::Participant monitor(run, secured, "monitor");
  dds::Reader<msg::EpisodeEndPubSubType> monitor_ends(monitor, dds::TopicKind::kEpisodeEnd);
  auto train = start_logged({NAVRL_BINARY, "train", "--config", cfg, "--run-dir", dir + "/run",
                             "--actors", "1", "--security", sec},
                            dir + "/train.log");

  int seen_by_monitor = 0, seen_by_stranger = 0;
  msg::EpisodeEnd e;
  msg::Control stop;
  stop.run_id(run_id);
  stop.command(msg::STOP);
  stop.target_actor(-1);
  std::optional<int> code;
  for (int i = 0; i < 1500 && !(code = train->wait(100ms)); ++i) {
    stop.sequence_number(1000000 + static_cast<std::uint64_t>(i));  // far ahead, every 100 ms
    stranger_control.write(stop);
    while (monitor_ends.take(e)) ++seen_by_monitor;
    while (stranger_ends.take(e)) ++seen_by_stranger;
  }
  ASSERT_TRUE(code.has_value()) << "the secured run did not finish";
  EXPECT_EQ(*code, 0);
  // Not stopped by the stranger:
  EXPECT_EQ(read_csv(dir + "/run/metrics.csv").rows.size(), std::size_t{kIterations});
  EXPECT_GT(seen_by_monitor, 0);  // an authenticated reader sees the run
  std::cerr << "episode ends seen by the secured monitor: " << seen_by_monitor << "\n";
  EXPECT_EQ(seen_by_stranger, 0);
  EXPECT_EQ(stranger_control.matched_readers(), 0);  // nobody secured ever matched it
  EXPECT_NE(slurp(dir + "/run/logs/learner.log").find("DDS Security as 'learner'"),
            std::string::npos);
}

TEST(SecuredRun, AMissingDirectoryIsAConfigError) {
  const std::string dir = tmp_dir("secmissing");
  auto p =
      start_logged({NAVRL_BINARY, "learner", "--security", dir + "/none"}, dir + "/learner.log");
  EXPECT_EQ(p->wait(30s).value_or(-1), 2);
  EXPECT_NE(slurp(dir + "/learner.log").find("key 'dds.security'"), std::string::npos);
}

}  // namespace
}  // namespace navrl
