#include "dds/bench_dds.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <random>
#include <sstream>

#include "cli/app.h"
#include "controlPubSubTypes.h"
#include "dds/endpoint.h"
#include "depth_framePubSubTypes.h"
#include "experience_chunkPubSubTypes.h"
#include "messages/experience_layout.h"
#include "messages/weights_codec.h"
#include "sim/observation_layout.h"
#include "util/clock.h"
#include "util/json.h"
#include "util/stop.h"
#include "util/subprocess.h"
#include "weightsPubSubTypes.h"

namespace navrl::dds {
namespace {

using Clock = std::chrono::steady_clock;
using msg::DepthFramePubSubType;
using msg::ExperienceChunkV2PubSubType;
using msg::WeightsPubSubType;

constexpr int kWarmup = 2;  // first samples of every topic, excluded from the statistics
constexpr const char* kBenchArchitecture = "bench/opaque";

struct Counts {
  int weights = 20;
  int chunks = 2000;
  int frames = 1000;
  int latency = 200;  // one-at-a-time samples for chunks and frames
  std::int64_t weights_bytes = 6'000'000;
  int depth_width = 480;
  int depth_height = 270;
  int chunk_steps = 8;
  int chunk_envs = 64;
};

void add_count_options(CLI::App& app, Counts& c) {
  app.add_option("--weights", c.weights, "6 MB weight blobs to send")->check(CLI::Range(1, 10000));
  app.add_option("--chunks", c.chunks, "experience chunks in the throughput burst")
      ->check(CLI::Range(1, 1000000));
  app.add_option("--frames", c.frames, "depth frames in the throughput burst")
      ->check(CLI::Range(1, 1000000));
  app.add_option("--latency-samples", c.latency, "one-at-a-time samples per topic for latency")
      ->check(CLI::Range(1, 100000));
  app.add_option("--weights-bytes", c.weights_bytes, "size of one weight blob [bytes]")
      ->check(CLI::Range(std::int64_t{1024}, std::int64_t{1} << 30));
}

// ---------------------------------------------------------------- peer (reader) process

struct PeerTopic {
  std::vector<std::pair<std::uint64_t, std::uint64_t>> received;  // (sequence, t_recv_ns)
  std::uint64_t bad = 0;
  std::string last_bad;
};

int run_peer(const Config& cfg, const Counts& counts, int timeout_s) {
  Participant participant(cfg.run, cfg.dds, "recorder");  // reads every topic
  Reader<WeightsPubSubType> weights(participant, TopicKind::kWeights);
  Reader<ExperienceChunkV2PubSubType> chunks(participant, TopicKind::kExperience);
  Reader<DepthFramePubSubType> frames(participant, TopicKind::kDepthFrame);
  Reader<msg::ControlPubSubType> control(participant, TopicKind::kControl);
  ReaderWaitSet waitset;
  waitset.add(weights);
  waitset.add(chunks);
  waitset.add(frames);
  waitset.add(control);

  messages::WeightsExpectation expect;
  expect.run_id = cfg.run.run_id;
  expect.kind = msg::POLICY;
  expect.architecture = kBenchArchitecture;
  expect.max_bytes = static_cast<std::uint64_t>(cfg.dds.weights_max_bytes);
  const messages::ChunkShape shape{static_cast<std::uint32_t>(counts.chunk_steps),
                                   static_cast<std::uint32_t>(counts.chunk_envs), 77, kActionDim};

  PeerTopic w, c, d;
  msg::Weights wm;
  msg::ExperienceChunkV2 cm;
  msg::DepthFrame dm;
  msg::Control ctrl;
  // Runs until the writer sends STOP (then drains what is still in flight) or the timeout.
  auto deadline = Clock::now() + std::chrono::seconds(timeout_s);
  bool stopping = false;
  while (Clock::now() < deadline && !stop_requested()) {
    if (!waitset.wait(std::chrono::milliseconds(200))) {
      if (stopping) break;  // drained
      continue;
    }
    while (control.take(ctrl)) {
      if (ctrl.command() == msg::STOP && !stopping) {
        stopping = true;
        deadline = std::min(deadline, Clock::now() + std::chrono::seconds(5));
      }
    }
    while (weights.take(wm)) {
      const std::uint64_t t = steady_ns();
      w.received.emplace_back(wm.version(), t);
      if (auto why = messages::check_weights(wm, expect); !why.empty()) {
        ++w.bad;
        w.last_bad = why;
      }
    }
    while (chunks.take(cm)) {
      const std::uint64_t t = steady_ns();
      c.received.emplace_back(cm.sequence_number(), t);
      if (auto why = messages::check_chunk(cm, &shape); !why.empty()) {
        ++c.bad;
        c.last_bad = why;
      }
    }
    while (frames.take(dm)) {
      const std::uint64_t t = steady_ns();
      d.received.emplace_back(dm.sequence_number(), t);
      if (auto why = messages::check_depth_frame(dm); !why.empty()) {
        ++d.bad;
        d.last_bad = why;
      }
    }
  }
  // One line per sample: "R <topic> <sequence> <t_recv_ns>", then "BAD <topic> <n> <why>".
  std::ostringstream out;
  const std::pair<const char*, const PeerTopic*> topics[] = {
      {"weights", &w}, {"experience", &c}, {"depth", &d}};
  for (const auto& [name, t] : topics) {
    for (const auto& [seq, ns] : t->received)
      out << "R " << name << ' ' << seq << ' ' << ns << '\n';
    out << "BAD " << name << ' ' << t->bad << ' ' << t->last_bad << '\n';
  }
  out << "DONE\n";
  std::cout << out.str() << std::flush;
  return 0;
}

// ---------------------------------------------------------------- parent (writer) process

struct Row {
  std::string profile;
  std::string payload;
  double sample_mb = 0;
  int sent = 0;
  int received = 0;
  double samples_per_s = 0;
  double mb_per_s = 0;
  double latency_p50_ms = 0;
  double latency_p99_ms = 0;
  std::uint64_t bad = 0;
};

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t i = std::min(v.size() - 1, static_cast<std::size_t>(p * (v.size() - 1) + 0.5));
  return v[i];
}

struct PeerReport {
  std::map<std::string, std::map<std::uint64_t, std::uint64_t>> received;  // seq -> t_ns
  std::map<std::string, std::uint64_t> bad;
  std::map<std::string, std::string> why;
  bool done = false;
};

PeerReport parse_peer(const std::string& text) {
  PeerReport r;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    std::istringstream ls(line);
    std::string tag, topic;
    ls >> tag >> topic;
    if (tag == "R") {
      std::uint64_t seq = 0, ns = 0;
      ls >> seq >> ns;
      r.received[topic].emplace(seq, ns);
    } else if (tag == "BAD") {
      ls >> r.bad[topic];
      std::getline(ls, r.why[topic]);
    } else if (tag == "DONE") {
      r.done = true;
    }
  }
  return r;
}

// Statistics over samples [first, first+count) of one topic: throughput from the first
// write to the last receive, latency per sample from its write to its receive.
struct Window {
  double throughput_s = 0;  // seconds from first write to last receive
  int received = 0;
  std::vector<double> latency_ms;
};

Window window(const std::vector<std::uint64_t>& t_write,
              const std::map<std::uint64_t, std::uint64_t>& rx, std::uint64_t first,
              std::uint64_t count) {
  Window w;
  std::uint64_t last_rx = 0;
  for (std::uint64_t s = first; s < first + count && s < t_write.size(); ++s) {
    auto it = rx.find(s);
    if (it == rx.end()) continue;
    ++w.received;
    last_rx = std::max(last_rx, it->second);
    w.latency_ms.push_back(static_cast<double>(it->second - t_write[s]) * 1e-6);
  }
  if (w.received > 0 && first < t_write.size()) {
    w.throughput_s = static_cast<double>(last_rx - t_write[first]) * 1e-9;
  }
  return w;
}

// "P+security" is profile P with DDS Security on (dds.security of the base config); every other
// row runs without it, so one run measures the cost of encryption.
constexpr const char* kSecuredSuffix = "+security";

std::vector<Row> bench_profile(const Config& base, const std::string& row_name, const Counts& n,
                               const std::string& config_file, bool verbose) {
  Config cfg = base;
  const auto plus = row_name.rfind(kSecuredSuffix);
  const bool secured = plus != std::string::npos && plus + 9 == row_name.size();
  const std::string profile = secured ? row_name.substr(0, plus) : row_name;
  if (secured && base.dds.security.empty()) {
    throw std::runtime_error("bench dds: profile '" + row_name + "' needs --security DIR");
  }
  if (!secured) cfg.dds.security.clear();
  cfg.dds.profile = profile;
  cfg.run.run_id = base.run.run_id + "-bench-" + std::to_string(getpid());
  const auto ms = [](int v) { return std::chrono::milliseconds(v); };

  std::vector<std::string> argv = {cli::self_executable(),
                                   "bench",
                                   "dds-peer",
                                   "--config",
                                   config_file,
                                   "--dds-profile",
                                   profile,
                                   "--set",
                                   "run.run_id=" + cfg.run.run_id,
                                   "--weights",
                                   std::to_string(n.weights),
                                   "--chunks",
                                   std::to_string(n.chunks),
                                   "--frames",
                                   std::to_string(n.frames),
                                   "--latency-samples",
                                   std::to_string(n.latency),
                                   "--weights-bytes",
                                   std::to_string(n.weights_bytes),
                                   "--set",
                                   "dds.security=" + cfg.dds.security};
  SpawnOptions spawn;
  spawn.capture_stdout = true;
  spawn.quiet_stderr = !verbose;
  ChildProcess peer(argv, spawn);

  // Secured, weights and control come from the learner's identity, experience and depth from
  // an actor's, as in a run (no identity may write all four); unsecured, one participant.
  Participant participant(cfg.run, cfg.dds, "learner");
  std::unique_ptr<Participant> actor_side;
  if (secured) actor_side = std::make_unique<Participant>(cfg.run, cfg.dds, "actor");
  Participant& actor_participant = actor_side ? *actor_side : participant;
  Writer<WeightsPubSubType> weights(participant, TopicKind::kWeights);
  Writer<ExperienceChunkV2PubSubType> chunks(actor_participant, TopicKind::kExperience);
  Writer<DepthFramePubSubType> frames(actor_participant, TopicKind::kDepthFrame);
  Writer<msg::ControlPubSubType> control(participant, TopicKind::kControl);
  for (WriterBase* w : std::initializer_list<WriterBase*>{&weights, &chunks, &frames, &control}) {
    if (!w->wait_for_readers(1, ms(30000))) {
      throw std::runtime_error("bench dds: the peer process did not match '" + w->topic_name() +
                               "' within 30 s (profile " + profile + ")");
    }
  }
  std::cerr << "bench dds: " << participant.description() << ": peer matched\n";

  // Payloads are made before timing; their content is random so nothing compresses.
  std::mt19937_64 rng(cfg.run.seed);
  std::vector<msg::Weights> blobs;
  for (int i = 0; i < kWarmup + n.weights; ++i) {
    std::vector<std::uint8_t> blob(static_cast<std::size_t>(n.weights_bytes));
    for (auto& b : blob) b = static_cast<std::uint8_t>(rng());
    blobs.push_back(messages::make_weights(cfg.run.run_id, msg::POLICY, i + 1, kBenchArchitecture,
                                           std::move(blob)));
  }
  msg::ExperienceChunkV2 chunk;
  messages::resize_chunk(chunk, {static_cast<std::uint32_t>(n.chunk_steps),
                                 static_cast<std::uint32_t>(n.chunk_envs), kObsDim, kActionDim});
  std::normal_distribution<float> normal;
  for (float& x : chunk.obs()) x = normal(rng);
  for (float& x : chunk.reward()) x = normal(rng);
  chunk.run_id(cfg.run.run_id);
  messages::seal_chunk(chunk);
  msg::DepthFrame frame;
  messages::resize_depth_frame(frame, n.depth_width, n.depth_height);
  for (auto& v : frame.depth_mm()) v = static_cast<std::uint16_t>(rng() % 10000);
  frame.run_id(cfg.run.run_id);
  frame.max_range_mm(10000);
  messages::seal_depth_frame(frame);

  // (a) weights: write, wait for the acknowledgment, next (how the learner broadcasts).
  std::vector<std::uint64_t> tw_weights(blobs.size() + 1, 0);  // index = version
  for (auto& b : blobs) {
    tw_weights[b.version()] = steady_ns();
    if (!weights.write(b)) {
      throw std::runtime_error("bench dds: weights write failed: " + weights.last_error());
    }
    if (!weights.wait_for_acknowledgments(ms(60000))) {
      std::cerr << "bench dds: weights v" << b.version() << " not acknowledged in 60 s\n";
      break;
    }
  }
  // (b), (c): a burst for throughput, then one-at-a-time samples for latency.
  auto stream = [&](auto& writer, auto& sample, int burst, std::vector<std::uint64_t>& t_write) {
    const int total = kWarmup + burst + n.latency;
    t_write.assign(total, 0);
    for (int i = 0; i < total && !stop_requested(); ++i) {
      sample.sequence_number(i);
      t_write[i] = steady_ns();
      if (!writer.write(sample)) {
        std::cerr << "bench dds: " << writer.topic_name() << " write " << i << " failed after "
                  << (steady_ns() - t_write[i]) / 1000000 << " ms: " << writer.last_error() << "\n";
      }
      const bool one_at_a_time = i < kWarmup || i >= kWarmup + burst;
      if (one_at_a_time || i == kWarmup + burst - 1) writer.wait_for_acknowledgments(ms(30000));
    }
  };
  std::vector<std::uint64_t> tw_chunks, tw_frames;
  stream(chunks, chunk, n.chunks, tw_chunks);
  stream(frames, frame, n.frames, tw_frames);
  msg::Control stop;
  stop.run_id(cfg.run.run_id);
  stop.command(msg::STOP);
  stop.target_actor(-1);
  control.write(stop);
  control.wait_for_acknowledgments(ms(10000));

  const std::string out = peer.read_stdout();
  const auto code = peer.wait(ms(30000));
  const PeerReport report = parse_peer(out);
  if (!report.done || !code || *code != 0) {
    throw std::runtime_error("bench dds: the peer process failed (exit " +
                             (code ? std::to_string(*code) : std::string("none")) +
                             "); rerun with --verbose");
  }

  std::vector<Row> rows;
  auto row = [&](const std::string& topic, const std::string& payload, double bytes,
                 const Window& tp, const Window& lat, int sent) {
    Row r;
    r.profile = row_name;
    r.payload = payload;
    r.sample_mb = bytes * 1e-6;
    r.sent = sent;
    r.received = tp.received;
    r.samples_per_s = tp.throughput_s > 0 ? tp.received / tp.throughput_s : 0;
    r.mb_per_s = r.samples_per_s * r.sample_mb;
    r.latency_p50_ms = percentile(lat.latency_ms, 0.5);
    r.latency_p99_ms = percentile(lat.latency_ms, 0.99);
    auto it = report.bad.find(topic);
    r.bad = it == report.bad.end() ? 0 : it->second;
    if (r.bad)
      std::cerr << "bench dds: " << r.bad << " bad " << topic << " samples:" << report.why.at(topic)
                << "\n";
    rows.push_back(r);
  };
  const auto& rw = report.received.count("weights") ? report.received.at("weights")
                                                    : std::map<std::uint64_t, std::uint64_t>{};
  const Window w = window(tw_weights, rw, kWarmup + 1, n.weights);
  row("weights", "weights " + std::to_string(n.weights_bytes / 1000000) + " MB",
      double(n.weights_bytes), w, w, n.weights);
  const auto rx = [&](const char* t) {
    return report.received.count(t) ? report.received.at(t)
                                    : std::map<std::uint64_t, std::uint64_t>{};
  };
  const double chunk_bytes = double(messages::chunk_payload_bytes(messages::shape_of(chunk)));
  row("experience",
      "experience " + std::to_string(n.chunk_steps) + "x" + std::to_string(n.chunk_envs),
      chunk_bytes, window(tw_chunks, rx("experience"), kWarmup, n.chunks),
      window(tw_chunks, rx("experience"), kWarmup + n.chunks, n.latency), n.chunks);
  row("depth", "depth " + std::to_string(n.depth_width) + "x" + std::to_string(n.depth_height),
      double(frame.depth_mm().size() * 2), window(tw_frames, rx("depth"), kWarmup, n.frames),
      window(tw_frames, rx("depth"), kWarmup + n.frames, n.latency), n.frames);
  return rows;
}

std::string json_key_suffix(const std::string& profile) {
  if (profile == "local") return "";
  if (profile == "builtin") return "_default";
  if (profile == "local+security") return "_secured";
  std::string s = "_";
  for (char ch : std::filesystem::path(profile).stem().string()) {
    s += std::isalnum(static_cast<unsigned char>(ch)) ? ch : '_';
  }
  return s;
}

void print_table(const std::vector<Row>& rows, std::ostream& os) {
  int profile_w = 10;  // profile files have long names
  for (const Row& r : rows) profile_w = std::max(profile_w, static_cast<int>(r.profile.size()) + 2);
  os << std::left << std::setw(profile_w) << "profile" << std::setw(22) << "payload" << std::right
     << std::setw(9) << "MB/sample" << std::setw(12) << "delivered" << std::setw(12) << "samples/s"
     << std::setw(11) << "MB/s" << std::setw(11) << "p50 [ms]" << std::setw(11) << "p99 [ms]"
     << std::setw(6) << "bad"
     << "\n";
  os << std::fixed;
  for (const Row& r : rows) {
    os << std::left << std::setw(profile_w) << r.profile << std::setw(22) << r.payload << std::right
       << std::setprecision(3) << std::setw(9) << r.sample_mb << std::setw(12)
       << (std::to_string(r.received) + "/" + std::to_string(r.sent)) << std::setprecision(1)
       << std::setw(12) << r.samples_per_s << std::setw(11) << r.mb_per_s << std::setprecision(2)
       << std::setw(11) << r.latency_p50_ms << std::setw(11) << r.latency_p99_ms << std::setw(6)
       << r.bad << "\n";
  }
  os.unsetf(std::ios::fixed);
}

void write_json(const std::vector<Row>& rows, const std::string& path) {
  JsonObject js;
  for (const Row& r : rows) {
    const std::string sfx = json_key_suffix(r.profile);
    const std::string topic = r.payload.substr(0, r.payload.find(' '));
    if (topic == "weights") {
      js.add("weights_mb_per_s" + sfx, r.mb_per_s);
      js.add("weights_per_s" + sfx, r.samples_per_s);
    } else if (topic == "experience") {
      js.add("experience_chunks_per_s" + sfx, r.samples_per_s);
      js.add("experience_mb_per_s" + sfx, r.mb_per_s);
    } else {
      js.add("depth_frames_per_s" + sfx, r.samples_per_s);
      js.add("depth_mb_per_s" + sfx, r.mb_per_s);
      js.add("depth_delivered_fraction" + sfx, r.sent ? double(r.received) / r.sent : 0.0);
    }
    js.add(topic + "_latency_p50_ms" + sfx, r.latency_p50_ms);
    js.add(topic + "_latency_p99_ms" + sfx, r.latency_p99_ms);
    js.add(topic + "_bad_samples" + sfx, double(r.bad));
  }
  js.write(path);
}

}  // namespace

void register_bench_dds(cli::CommandRegistry& registry) {
  CLI::App& bench = registry.group("bench", "benchmarks that print a table (and --json)");

  auto counts = std::make_shared<Counts>();
  auto json = std::make_shared<std::string>();
  auto profiles =
      std::make_shared<std::vector<std::string>>(std::vector<std::string>{"local", "builtin"});
  auto verbose = std::make_shared<bool>(false);
  CLI::App& sub = registry.add(
      &bench, "dds", "DDS throughput and latency between two processes", [=](const Config& cfg) {
        const std::string cfg_file = (std::filesystem::temp_directory_path() /
                                      ("navrl-bench-dds-" + std::to_string(getpid()) + ".yaml"))
                                         .string();
        save_config(cfg, cfg_file);
        std::vector<Row> rows;
        std::vector<std::string> list = *profiles;
        // --security DIR: the local profile again with DDS Security, beside the others.
        if (!cfg.dds.security.empty() &&
            std::find(list.begin(), list.end(), "local+security") == list.end()) {
          list.push_back("local+security");
        }
        for (const std::string& p : list) {
          std::cerr << "bench dds: profile " << p << " ...\n";
          auto r = bench_profile(cfg, p, *counts, cfg_file, *verbose);
          rows.insert(rows.end(), r.begin(), r.end());
          if (stop_requested()) break;
        }
        std::filesystem::remove(cfg_file);
        print_table(rows, std::cout);
        if (!json->empty()) {
          write_json(rows, *json);
          std::cerr << "bench dds: wrote " << *json << "\n";
        }
        for (const Row& r : rows) {
          if (r.bad) return 1;
        }
        return 0;
      });
  add_count_options(sub, *counts);
  sub.add_option("--json", *json, "also write the results as a flat JSON object");
  sub.add_option("--profiles", *profiles,
                 "transport profiles to compare; P+security = P with DDS Security (--security "
                 "DIR adds local+security)")
      ->delimiter(',');
  sub.add_flag("--verbose", *verbose, "show the peer process' log");

  auto peer_counts = std::make_shared<Counts>();
  auto timeout = std::make_shared<int>(300);
  CLI::App& peer =
      registry.add(&bench, "dds-peer", "the reading side of 'bench dds' (internal)",
                   [=](const Config& cfg) { return run_peer(cfg, *peer_counts, *timeout); });
  add_count_options(peer, *peer_counts);
  peer.add_option("--timeout", *timeout, "give up after this many seconds");
  peer.group("");  // hidden from --help
}

}  // namespace navrl::dds
