#include "log/recorder.h"

#include <chrono>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include "dds/endpoint.h"
#include "dds/participant.h"
#include "log/experience_log.h"
#include "log/log_topics.h"
#include "messages/cdr.h"
#include "util/duration.h"
#include "util/stop.h"

namespace navrl::log {

namespace {

using Clock = std::chrono::steady_clock;
using dds::TopicKind;

std::int64_t unix_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::int64_t i64(std::uint64_t v) { return static_cast<std::int64_t>(v); }

// The side-index fields of each message type.
IndexFields index_of(const msg::ExperienceChunkV2& m) {
  return {m.actor_id(), i64(m.policy_version()), i64(m.encoder_version()),
          i64(m.sequence_number())};
}
IndexFields index_of(const msg::DepthFrame& m) {
  return {m.actor_id(), i64(m.policy_version()), i64(m.encoder_version()),
          i64(m.sequence_number())};
}
IndexFields index_of(const msg::EpisodeEnd& m) {
  return {m.actor_id(), i64(m.policy_version()), i64(m.encoder_version()), i64(m.episode_index())};
}
IndexFields index_of(const msg::ActorStatus& m) {
  return {m.actor_id(), i64(m.policy_version()), i64(m.encoder_version()),
          i64(m.sequence_number())};
}
IndexFields index_of(const msg::Weights& m) {
  IndexFields f;
  (m.kind() == msg::POLICY ? f.policy_version : f.encoder_version) = i64(m.version());
  return f;
}
IndexFields index_of(const msg::Control& m) {
  return {-1, i64(m.policy_version()), -1, i64(m.sequence_number())};
}

// --- record ---

struct TopicTap {
  virtual ~TopicTap() = default;
  virtual std::uint64_t drain(LogWriter& log) = 0;  // messages written
  virtual dds::ReaderBase& reader() = 0;
};

template <class PST>
struct TypedTap : TopicTap {
  dds::Reader<PST> r;
  std::int64_t topic_id;
  typename PST::type m;
  TypedTap(dds::Participant& p, TopicKind kind, LogWriter& log)
      : r(p, kind), topic_id(log.topic(dds::topic_name(p.run_id(), kind), PST().getName())) {}
  std::uint64_t drain(LogWriter& log) override {
    std::uint64_t n = 0;
    while (r.take(m)) {
      log.write(topic_id, unix_ns(), messages::to_cdr<PST>(m), index_of(m));
      ++n;
    }
    return n;
  }
  dds::ReaderBase& reader() override { return r; }
};

}  // namespace

int record(const Config& cfg, const RecordOptions& o, const std::atomic<bool>* stop) {
  if (o.output.empty()) throw std::invalid_argument("navrl record: --output FILE is required");
  std::ostringstream meta;
  meta << "navrl_log: 1\nrun_id: \"" << cfg.run.run_id << "\"\npreset: \"" << cfg.run.preset
       << "\"\nseed: " << cfg.run.seed << "\n";
  LogWriter log(o.output, meta.str(), static_cast<std::int64_t>(o.max_mb * 1024 * 1024),
                o.commit_ms);
  dds::Participant p(cfg.run, cfg.dds, "recorder");
  std::vector<std::unique_ptr<TopicTap>> taps;
  dds::ReaderWaitSet waitset;
  for (const std::string& name : o.topics) {
    with_type(kind_of(name), [&](auto type) {
      using PST = decltype(type);
      taps.push_back(std::make_unique<TypedTap<PST>>(p, kind_of(name), log));
    });
    waitset.add(taps.back()->reader());
  }
  std::cerr << "record: run '" << cfg.run.run_id << "', " << p.description() << ", topics";
  for (const std::string& t : o.topics) std::cerr << " " << t;
  std::cerr << " -> " << o.output << "\n";
  const auto start = Clock::now();
  auto last_line = start;
  std::uint64_t at_last_line = 0, bytes_at_last_line = 0;
  while (!stop_requested() && !(stop && stop->load())) {
    const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
    if (o.duration_s > 0 && elapsed >= o.duration_s) break;
    waitset.wait(std::chrono::milliseconds(100));
    for (auto& t : taps) t->drain(log);
    log.commit_if_due();
    if (Clock::now() - last_line > std::chrono::seconds(2)) {
      const double dt = std::chrono::duration<double>(Clock::now() - last_line).count();
      std::cerr << std::fixed << std::setprecision(1) << "record: " << log.messages()
                << " messages (" << static_cast<double>(log.messages() - at_last_line) / dt
                << "/s), " << static_cast<double>(log.payload_bytes()) / 1e6 << " MB ("
                << static_cast<double>(log.payload_bytes() - bytes_at_last_line) / 1e6 / dt
                << " MB/s), " << log.files().size() << " file(s), " << format_duration(elapsed)
                << "\n";
      last_line = Clock::now();
      at_last_line = log.messages();
      bytes_at_last_line = log.payload_bytes();
    }
  }
  for (auto& t : taps) t->drain(log);
  log.commit();
  std::cerr << "record: wrote " << log.messages() << " messages, "
            << static_cast<double>(log.payload_bytes()) / 1e6 << " MB to";
  for (const std::string& f : log.files()) std::cerr << " " << f;
  std::cerr << "\n";
  return 0;
}

}  // namespace navrl::log
