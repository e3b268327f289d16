// `navrl record`, `navrl replay`, `navrl log info`, `navrl log export` (DESIGN.md §9): DDS
// samples of a run to an experience log and back.
#include "log/log_commands.h"

#include <chrono>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <thread>

#include "cli/app.h"
#include "dds/endpoint.h"
#include "dds/participant.h"
#include "log/experience_log.h"
#include "log/log_export.h"
#include "log/log_topics.h"
#include "log/recorder.h"
#include "messages/cdr.h"
#include "messages/experience_layout.h"
#include "util/duration.h"
#include "util/json.h"
#include "util/stop.h"

namespace navrl::log {

namespace {

using Clock = std::chrono::steady_clock;
using dds::TopicKind;

// --- filters shared by replay and export ---

struct FilterOptions {
  std::vector<std::string> topics;
  std::vector<std::int64_t> actors;
  std::string versions;  // "A:B" policy versions
  double from_s = -std::numeric_limits<double>::infinity();
  double to_s = std::numeric_limits<double>::infinity();

  void add_to(CLI::App& app) {
    app.add_option("--topics", topics, "only these topics (experience,depth,weights,...)")
        ->delimiter(',');
    app.add_option("--actors", actors, "only messages of these actor ids")->delimiter(',');
    app.add_option("--versions", versions, "only policy versions A:B (either side may be empty)");
    app.add_option("--from", from_s, "only messages this many seconds after the log's first");
    app.add_option("--to", to_s, "only messages up to this many seconds after the first");
  }

  LogFilter filter() const {
    LogFilter f;
    f.topic_suffixes = suffixes_of(topics);
    f.actors.insert(actors.begin(), actors.end());
    if (!versions.empty()) {
      const auto colon = versions.find(':');
      if (colon == std::string::npos) {
        throw std::invalid_argument("--versions '" + versions + "': expected A:B");
      }
      const std::string a = versions.substr(0, colon), b = versions.substr(colon + 1);
      try {
        if (!a.empty()) f.min_policy_version = std::stoll(a);
        if (!b.empty()) f.max_policy_version = std::stoll(b);
      } catch (const std::exception&) {
        throw std::invalid_argument("--versions '" + versions + "': expected integers A:B");
      }
    }
    f.from_s = from_s;
    f.to_s = to_s;
    return f;
  }
};

// --- replay ---

struct TopicPublisher {
  virtual ~TopicPublisher() = default;
  virtual bool publish(const std::vector<std::uint8_t>& cdr, const std::string& run_id) = 0;
  virtual dds::WriterBase& writer() = 0;
  std::string last_error() { return malformed ? "malformed CDR" : writer().last_error(); }
  bool malformed = false;
};

template <class PST>
struct TypedPublisher : TopicPublisher {
  dds::Writer<PST> w;
  typename PST::type m;
  TypedPublisher(dds::Participant& p, TopicKind kind) : w(p, kind) {}
  bool publish(const std::vector<std::uint8_t>& cdr, const std::string& run_id) override {
    malformed = !messages::from_cdr<PST>(cdr.data(), cdr.size(), m);
    if (malformed) return false;
    if (!run_id.empty() && m.run_id() != run_id) {
      m.run_id(run_id);
      if constexpr (std::is_same_v<PST, msg::ExperienceChunkV2PubSubType>) messages::seal_chunk(m);
    }
    return w.write(m);
  }
  dds::WriterBase& writer() override { return w; }
};

struct ReplayOptions {
  std::string input;
  std::string rate = "1";
  std::string run_id;  // publish as this run (default: the log's)
  int wait_readers = 0;
  FilterOptions filter;
};

int replay(const Config& cfg, const ReplayOptions& o) {
  LogReader reader(o.input);
  double rate = 0;  // 0: as fast as possible
  if (o.rate != "max") {
    try {
      rate = std::stod(o.rate);
    } catch (const std::exception&) {
      rate = -1;
    }
    if (!(rate > 0)) {
      throw std::invalid_argument("--rate '" + o.rate + "': expected a factor > 0 or 'max'");
    }
  }
  std::string log_run;
  for (const TopicInfo& t : reader.topics()) {
    if (log_run.empty()) log_run = run_id_of(t.name);
  }
  RunConfig run = cfg.run;
  run.run_id = o.run_id.empty() ? log_run : o.run_id;
  if (run.run_id.empty()) throw LogError("replay: '" + o.input + "' has no navrl topics");
  dds::Participant p(run, cfg.dds);
  std::map<std::int64_t, std::unique_ptr<TopicPublisher>> publishers;  // by topic id
  std::map<std::int64_t, std::string> topic_names;
  for (const TopicInfo& t : reader.topics()) topic_names[t.id] = t.name;
  const LogFilter filter = o.filter.filter();
  for (const TopicInfo& t : reader.topics()) {
    const std::string suffix = topic_suffix_of(t.name);
    if (!filter.topic_suffixes.empty() && !filter.topic_suffixes.count(suffix)) continue;
    const TopicKind kind = kind_of(suffix);
    check_recorded_type("replay: '" + o.input + "'", t.name, t.type, kind);
    with_type(kind, [&](auto type) {
      using PST = decltype(type);
      publishers[t.id] = std::make_unique<TypedPublisher<PST>>(p, kind);
    });
    if (o.wait_readers > 0 &&
        !publishers[t.id]->writer().wait_for_readers(o.wait_readers, std::chrono::seconds(60))) {
      throw LogError("replay: fewer than " + std::to_string(o.wait_readers) + " readers of " +
                     t.name + " matched within 60 s");
    }
  }
  std::cerr << "replay: " << o.input << " as run '" << run.run_id << "' at "
            << (rate > 0 ? o.rate + "x" : std::string("max")) << " rate, " << p.description()
            << "\n";
  const auto start = Clock::now();
  auto last_line = start;
  std::int64_t first_ns = -1;
  std::uint64_t sent = 0, failed = 0;
  reader.for_each(filter, [&](const LogMessage& m) {
    if (stop_requested()) return false;
    const auto pub = publishers.find(m.topic_id);
    if (pub == publishers.end()) return true;
    if (first_ns < 0) first_ns = m.timestamp_ns;
    if (rate > 0) {
      const auto due = start + std::chrono::nanoseconds(static_cast<std::int64_t>(
                                   static_cast<double>(m.timestamp_ns - first_ns) / rate));
      std::this_thread::sleep_until(due);
    }
    if (pub->second->publish(m.data, run.run_id)) {
      ++sent;
    } else {
      ++failed;
      if (failed <= 10) {
        std::cerr << "replay: message " << m.id << " on " << topic_names[m.topic_id]
                  << " not published: " << pub->second->last_error() << "\n";
      }
    }
    if (Clock::now() - last_line > std::chrono::seconds(2)) {
      std::cerr << "replay: " << sent << " messages sent, " << failed << " failed, "
                << format_duration(std::chrono::duration<double>(Clock::now() - start).count())
                << "\n";
      last_line = Clock::now();
    }
    return true;
  });
  const double wall = std::chrono::duration<double>(Clock::now() - start).count();
  // Reliable delivery of the tail before the writers go away.
  for (auto& [id, pub] : publishers)
    pub->writer().wait_for_acknowledgments(std::chrono::seconds(5));
  std::cerr << "replay: sent " << sent << " messages in " << std::fixed << std::setprecision(2)
            << wall << " s (" << failed << " failed: malformed or not accepted by DDS)\n";
  return failed ? 1 : 0;
}

// --- log info / export ---

int info(const std::string& path, const std::string& json) {
  LogReader reader(path);
  const LogSummary s = reader.summary();
  const double span = static_cast<double>(s.last_ns - s.first_ns) / 1e9;
  std::cout << path << ": " << s.messages << " messages, " << std::fixed << std::setprecision(1)
            << static_cast<double>(s.file_bytes) / 1e6 << " MB on disk, " << std::setprecision(2)
            << span << " s\n";
  std::cout << std::left << std::setw(36) << "topic" << std::right << std::setw(12) << "messages"
            << std::setw(12) << "MB"
            << "\n";
  for (const TopicSummary& t : s.topics) {
    std::cout << std::left << std::setw(36) << t.topic.name << std::right << std::setw(12)
              << t.messages << std::setw(12) << std::setprecision(2)
              << static_cast<double>(t.bytes) / 1e6 << "\n";
  }
  std::cout << "actors:";
  for (std::int64_t a : s.actors) std::cout << " " << a;
  std::cout << "\npolicy versions " << s.min_policy_version << "-" << s.max_policy_version
            << ", encoder versions " << s.min_encoder_version << "-" << s.max_encoder_version
            << "\n";
  if (!json.empty()) {
    JsonObject j;
    j.add("messages", static_cast<double>(s.messages));
    j.add("file_bytes", static_cast<double>(s.file_bytes));
    j.add("span_s", span);
    j.add("actors", static_cast<double>(s.actors.size()));
    j.add("min_policy_version", static_cast<double>(s.min_policy_version));
    j.add("max_policy_version", static_cast<double>(s.max_policy_version));
    for (const TopicSummary& t : s.topics) {
      j.add("messages_" + topic_suffix_of(t.topic.name), static_cast<double>(t.messages));
    }
    j.write(json);
  }
  return 0;
}

// CSV of the selected messages' index; with a .h5 output, the selected depth frames as a
// depth dataset (navrl vae-train reads it).
int export_log(const std::string& path, const std::string& output, const FilterOptions& fo) {
  LogReader reader(path);
  LogFilter f = fo.filter();
  std::map<std::int64_t, std::string> topic_names;
  for (const TopicInfo& t : reader.topics()) topic_names[t.id] = t.name;
  const bool h5 = output.size() > 3 && output.substr(output.size() - 3) == ".h5";
  std::uint64_t n = 0;
  if (h5) {
    n = export_depth_frames(path, output, f);
  } else {
    std::ofstream csv(output);
    if (!csv) throw LogError("log export: cannot write '" + output + "'");
    csv << "id,timestamp_ns,topic,actor_id,policy_version,encoder_version,sequence_number,bytes\n";
    reader.for_each(f, [&](const LogMessage& m) {
      csv << m.id << ',' << m.timestamp_ns << ',' << topic_suffix_of(topic_names[m.topic_id]) << ','
          << m.index.actor_id << ',' << m.index.policy_version << ',' << m.index.encoder_version
          << ',' << m.index.sequence_number << ',' << m.data.size() << '\n';
      ++n;
      return true;
    });
  }
  std::cerr << "log export: " << n << " " << (h5 ? "depth frames" : "messages") << " -> " << output
            << "\n";
  return 0;
}

}  // namespace

void register_log_commands(cli::CommandRegistry& registry) {
  auto rec = std::make_shared<RecordOptions>();
  CLI::App& r = registry.add(nullptr, "record", "write a run's DDS topics to an experience log",
                             [rec](const Config& cfg) { return record(cfg, *rec, nullptr); });
  r.add_option("--output,-o", rec->output, "log file to create (.db3)")->required();
  r.add_option("--topics", rec->topics, "topics to record")->delimiter(',');
  r.add_option("--max-mb", rec->max_mb, "start a new file after this many MB (0: one file)");
  r.add_option("--duration", rec->duration_s, "stop after this many seconds (0: at SIGINT)");
  r.add_option("--commit-ms", rec->commit_ms, "commit period: at most this much is lost on a crash")
      ->check(CLI::Range(10, 10000));

  auto rep = std::make_shared<ReplayOptions>();
  CLI::App& p = registry.add(nullptr, "replay", "publish an experience log onto DDS",
                             [rep](const Config& cfg) { return replay(cfg, *rep); });
  p.add_option("input", rep->input, "log file")->required();
  p.add_option("--rate", rep->rate, "pace: a multiple of the recorded one, or 'max'");
  p.add_option("--run-id", rep->run_id, "publish as this run id (default: the log's)");
  p.add_option("--wait-readers", rep->wait_readers,
               "wait for this many readers on every replayed topic before the first message");
  rep->filter.add_to(p);

  CLI::App& group = registry.group("log", "inspect and export experience logs");
  auto path = std::make_shared<std::string>();
  auto json = std::make_shared<std::string>();
  CLI::App& i = registry.add(
      &group, "info", "topics, counts, time span, actors, versions, size",
      [path, json](const Config&) { return info(*path, *json); }, /*print_config=*/false);
  i.add_option("input", *path, "log file")->required();
  i.add_option("--json", *json, "also write a flat JSON summary");

  auto out = std::make_shared<std::string>();
  auto exf = std::make_shared<FilterOptions>();
  CLI::App& e = registry.add(
      &group, "export", "the selected messages' index as CSV, or depth frames as HDF5 (.h5)",
      [path, out, exf](const Config&) { return export_log(*path, *out, *exf); },
      /*print_config=*/false);
  e.add_option("input", *path, "log file")->required();
  e.add_option("--output,-o", *out, "CSV file, or .h5 for a depth dataset")->required();
  exf->add_to(e);
}

}  // namespace navrl::log
