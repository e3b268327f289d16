#pragma once
// The experience log (DESIGN.md §9): DDS samples as CDR bytes in one SQLite file (WAL) with
// the rosbag2 sqlite3 layout, so rosbag2 tooling and plain `sqlite3` can read it:
//
//   schema(schema_version, ros_distro)
//   metadata(id, metadata_version, metadata)            one YAML text: navrl, run, split
//   topics(id, name, type, serialization_format='cdr', offered_qos_profiles,
//          type_description_hash)
//   messages(id, topic_id, timestamp, data)             timestamp: receive time, ns since
//                                                       the Unix epoch; index timestamp_idx
//
// plus the side index navrl_index(message_id, actor_id, policy_version, encoder_version,
// sequence_number) for selecting by actor and version without decoding `data` (-1 where a
// message has no such field).
//
// The writer commits a transaction every commit_ms, so a killed recorder loses at most that
// much; SQLite's WAL keeps the file consistent. With max_bytes > 0 it starts a new file
// (<stem>_1.db3, <stem>_2.db3, ...) once the current one is larger.

#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

struct sqlite3;
struct sqlite3_stmt;

namespace navrl::log {

class LogError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Fields of a message that the side index keeps; -1: the message has none.
struct IndexFields {
  std::int64_t actor_id = -1;
  std::int64_t policy_version = -1;
  std::int64_t encoder_version = -1;
  std::int64_t sequence_number = -1;
};

struct TopicInfo {
  std::int64_t id = 0;
  std::string name;  // DDS topic name, e.g. navrl/<run_id>/experience
  std::string type;  // IDL type name, e.g. navrl::msg::ExperienceChunkV2
};

struct LogMessage {
  std::int64_t id = 0;
  std::int64_t topic_id = 0;
  std::int64_t timestamp_ns = 0;
  std::vector<std::uint8_t> data;  // CDR bytes as on the wire
  IndexFields index;
};

class LogWriter {
 public:
  // Creates `path` (an existing file is refused: logs are never overwritten). `metadata`
  // is free YAML text stored in the metadata table (run id, config, ...).
  LogWriter(const std::string& path, std::string metadata, std::int64_t max_bytes = 0,
            int commit_ms = 200);
  ~LogWriter();  // commits and closes
  LogWriter(const LogWriter&) = delete;
  LogWriter& operator=(const LogWriter&) = delete;

  // The topic's id (registered once per file; repeated calls return the same id).
  std::int64_t topic(const std::string& name, const std::string& type);
  void write(std::int64_t topic_id, std::int64_t timestamp_ns, const std::vector<std::uint8_t>& cdr,
             const IndexFields& index);
  void commit();  // makes everything written so far durable
  // Commits (and splits) if commit_ms has passed since the last commit: call it regularly,
  // so a quiet spell does not leave the last messages uncommitted.
  void commit_if_due();

  std::uint64_t messages() const { return messages_; }
  std::uint64_t payload_bytes() const { return payload_bytes_; }
  const std::vector<std::string>& files() const { return files_; }

 private:
  void open_file(const std::string& path);
  void close_file();
  void maybe_split();

  std::string base_, metadata_;
  std::int64_t max_bytes_;
  int commit_ms_;
  sqlite3* db_ = nullptr;
  sqlite3_stmt* insert_message_ = nullptr;
  sqlite3_stmt* insert_index_ = nullptr;
  std::map<std::string, std::pair<std::string, std::int64_t>> topics_;  // name -> type, id
  std::vector<std::string> files_;
  std::uint64_t messages_ = 0, payload_bytes_ = 0, bytes_in_file_ = 0;
  std::int64_t last_commit_ms_ = 0;
  bool in_transaction_ = false;
};

// Which messages a reader visits. Empty sets and the default bounds select everything.
struct LogFilter {
  std::set<std::string> topic_suffixes;  // "experience", "depth", ... (topic name's last part)
  std::set<std::int64_t> actors;
  std::int64_t min_policy_version = std::numeric_limits<std::int64_t>::min();
  std::int64_t max_policy_version = std::numeric_limits<std::int64_t>::max();
  double from_s = -std::numeric_limits<double>::infinity();  // since the log's first message
  double to_s = std::numeric_limits<double>::infinity();
};

struct TopicSummary {
  TopicInfo topic;
  std::uint64_t messages = 0, bytes = 0;
};

struct LogSummary {
  std::vector<TopicSummary> topics;
  std::uint64_t messages = 0, file_bytes = 0;
  std::int64_t first_ns = 0, last_ns = 0;
  std::set<std::int64_t> actors;
  std::int64_t min_policy_version = -1, max_policy_version = -1;
  std::int64_t min_encoder_version = -1, max_encoder_version = -1;
  std::string metadata;
};

class LogReader {
 public:
  // Opens read-only; LogError naming the file and what is wrong if it is missing, not
  // SQLite, or not a navrl log.
  explicit LogReader(const std::string& path);
  ~LogReader();
  LogReader(const LogReader&) = delete;
  LogReader& operator=(const LogReader&) = delete;

  const std::vector<TopicInfo>& topics() const { return topics_; }
  // Visits the selected messages in timestamp order (ties by id) until `visit` returns
  // false; returns how many were visited.
  std::uint64_t for_each(const LogFilter& filter,
                         const std::function<bool(const LogMessage&)>& visit) const;
  LogSummary summary() const;

 private:
  std::string path_;
  sqlite3* db_ = nullptr;
  std::vector<TopicInfo> topics_;
  std::int64_t first_ns_ = 0;
};

// The last part of a topic name: "navrl/run/experience" -> "experience".
std::string topic_suffix_of(const std::string& topic_name);

}  // namespace navrl::log
