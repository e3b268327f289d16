#include "log/experience_log.h"

#include <sqlite3.h>

#include <chrono>
#include <filesystem>
#include <fstream>

namespace navrl::log {

namespace {

namespace fs = std::filesystem;

std::int64_t steady_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

void exec(sqlite3* db, const std::string& sql, const std::string& what) {
  char* err = nullptr;
  if (sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string msg = err ? err : sqlite3_errmsg(db);
    sqlite3_free(err);
    throw LogError("experience log: " + what + ": " + msg);
  }
}

sqlite3_stmt* prepare(sqlite3* db, const std::string& sql) {
  sqlite3_stmt* s = nullptr;
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &s, nullptr) != SQLITE_OK) {
    throw LogError("experience log: cannot prepare '" + sql + "': " + sqlite3_errmsg(db));
  }
  return s;
}

// Owns a prepared statement for one query.
struct Statement {
  sqlite3_stmt* s;
  Statement(sqlite3* db, const std::string& sql) : s(prepare(db, sql)) {}
  ~Statement() { sqlite3_finalize(s); }
  bool step() {
    const int rc = sqlite3_step(s);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    throw LogError(std::string("experience log: query failed: ") +
                   sqlite3_errmsg(sqlite3_db_handle(s)));
  }
  std::int64_t i64(int col) const { return sqlite3_column_int64(s, col); }
  std::string text(int col) const {
    const auto* t = sqlite3_column_text(s, col);
    return t ? reinterpret_cast<const char*>(t) : "";
  }
};

// "<dir>/<stem>_<k><ext>" for split k > 0.
std::string split_path(const std::string& base, int k) {
  if (k == 0) return base;
  const fs::path p(base);
  return (p.parent_path() / (p.stem().string() + "_" + std::to_string(k) + p.extension().string()))
      .string();
}

constexpr const char* kSchema = R"sql(
CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);
CREATE TABLE metadata(id INTEGER PRIMARY KEY, metadata_version INTEGER NOT NULL,
                      metadata TEXT NOT NULL);
CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL,
                    serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL,
                    type_description_hash TEXT NOT NULL);
CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL,
                      timestamp INTEGER NOT NULL, data BLOB NOT NULL);
CREATE INDEX timestamp_idx ON messages (timestamp ASC);
CREATE TABLE navrl_index(message_id INTEGER PRIMARY KEY, actor_id INTEGER NOT NULL,
                         policy_version INTEGER NOT NULL, encoder_version INTEGER NOT NULL,
                         sequence_number INTEGER NOT NULL);
CREATE INDEX navrl_actor_idx ON navrl_index (actor_id, policy_version);
INSERT INTO schema VALUES (4, 'navrl');
)sql";

// The reliability/durability navrl's topics offer (dds/topics.h), in rosbag2's QoS YAML.
std::string offered_qos(const std::string& name) {
  const std::string s = topic_suffix_of(name);
  const bool transient = s == "weights" || s == "control";
  return std::string("- history: ") + (s == "experience" || s == "episode_end" ? "2" : "1") +
         "\n  reliability: 1\n  durability: " + (transient ? "1" : "2") + "\n";
}

}  // namespace

std::string topic_suffix_of(const std::string& topic_name) {
  const auto at = topic_name.rfind('/');
  return at == std::string::npos ? topic_name : topic_name.substr(at + 1);
}

// --- writer ---

LogWriter::LogWriter(const std::string& path, std::string metadata, std::int64_t max_bytes,
                     int commit_ms)
    : base_(path), metadata_(std::move(metadata)), max_bytes_(max_bytes), commit_ms_(commit_ms) {
  open_file(path);
}

LogWriter::~LogWriter() {
  try {
    close_file();
  } catch (const std::exception&) {
    // Destructors do not throw; the last transaction is what a crash would lose too.
  }
}

void LogWriter::open_file(const std::string& path) {
  if (fs::exists(path)) {
    throw LogError("experience log: '" + path + "' exists; logs are never overwritten");
  }
  if (fs::path(path).has_parent_path()) fs::create_directories(fs::path(path).parent_path());
  if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr) !=
      SQLITE_OK) {
    const std::string msg = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw LogError("experience log: cannot create '" + path + "': " + msg);
  }
  // WAL: readers (navrl log info) see committed data while recording goes on; NORMAL
  // sync keeps the file consistent through a crash of this process.
  exec(db_, "PRAGMA journal_mode=WAL; PRAGMA synchronous=NORMAL;", "opening " + path);
  exec(db_, kSchema, "creating the tables of " + path);
  Statement meta(db_, "INSERT INTO metadata(metadata_version, metadata) VALUES (1, ?)");
  const std::string text = metadata_ + "split_index: " + std::to_string(files_.size()) + "\n";
  sqlite3_bind_text(meta.s, 1, text.c_str(), -1, SQLITE_TRANSIENT);
  meta.step();
  insert_message_ =
      prepare(db_, "INSERT INTO messages(topic_id, timestamp, data) VALUES (?, ?, ?)");
  insert_index_ = prepare(db_, "INSERT INTO navrl_index VALUES (?, ?, ?, ?, ?)");
  files_.push_back(path);
  bytes_in_file_ = 0;
  // Topics are per file: every split is a complete log on its own.
  auto topics = std::move(topics_);
  topics_.clear();
  for (const auto& [name, type_id] : topics) topic(name, type_id.first);
  last_commit_ms_ = steady_ms();
}

void LogWriter::close_file() {
  if (!db_) return;
  commit();
  sqlite3_finalize(insert_message_);
  sqlite3_finalize(insert_index_);
  insert_message_ = insert_index_ = nullptr;
  exec(db_, "PRAGMA wal_checkpoint(TRUNCATE);", "checkpointing " + files_.back());
  sqlite3_close(db_);
  db_ = nullptr;
}

std::int64_t LogWriter::topic(const std::string& name, const std::string& type) {
  if (const auto it = topics_.find(name); it != topics_.end()) return it->second.second;
  Statement s(db_,
              "INSERT INTO topics(name, type, serialization_format, offered_qos_profiles, "
              "type_description_hash) VALUES (?, ?, 'cdr', ?, '')");
  const std::string qos = offered_qos(name);
  sqlite3_bind_text(s.s, 1, name.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(s.s, 2, type.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(s.s, 3, qos.c_str(), -1, SQLITE_TRANSIENT);
  s.step();
  const std::int64_t id = sqlite3_last_insert_rowid(db_);
  topics_[name] = {type, id};
  return id;
}

void LogWriter::write(std::int64_t topic_id, std::int64_t timestamp_ns,
                      const std::vector<std::uint8_t>& cdr, const IndexFields& index) {
  if (!in_transaction_) {
    exec(db_, "BEGIN", "starting a transaction");
    in_transaction_ = true;
  }
  sqlite3_bind_int64(insert_message_, 1, topic_id);
  sqlite3_bind_int64(insert_message_, 2, timestamp_ns);
  sqlite3_bind_blob64(insert_message_, 3, cdr.data(), cdr.size(), SQLITE_STATIC);
  if (sqlite3_step(insert_message_) != SQLITE_DONE) {
    throw LogError(std::string("experience log: cannot write a message: ") + sqlite3_errmsg(db_));
  }
  sqlite3_reset(insert_message_);
  sqlite3_bind_int64(insert_index_, 1, sqlite3_last_insert_rowid(db_));
  sqlite3_bind_int64(insert_index_, 2, index.actor_id);
  sqlite3_bind_int64(insert_index_, 3, index.policy_version);
  sqlite3_bind_int64(insert_index_, 4, index.encoder_version);
  sqlite3_bind_int64(insert_index_, 5, index.sequence_number);
  if (sqlite3_step(insert_index_) != SQLITE_DONE) {
    throw LogError(std::string("experience log: cannot index a message: ") + sqlite3_errmsg(db_));
  }
  sqlite3_reset(insert_index_);
  ++messages_;
  payload_bytes_ += cdr.size();
  bytes_in_file_ += cdr.size();
  commit_if_due();
}

void LogWriter::commit_if_due() {
  if (steady_ms() - last_commit_ms_ >= commit_ms_) {
    commit();
    maybe_split();
  }
}

void LogWriter::commit() {
  if (in_transaction_) {
    exec(db_, "COMMIT", "committing");
    in_transaction_ = false;
  }
  last_commit_ms_ = steady_ms();
}

void LogWriter::maybe_split() {
  if (max_bytes_ <= 0 || static_cast<std::int64_t>(bytes_in_file_) < max_bytes_) return;
  close_file();
  open_file(split_path(base_, static_cast<int>(files_.size())));
}

// --- reader ---

LogReader::LogReader(const std::string& path) : path_(path) {
  if (!fs::exists(path)) throw LogError("experience log: no file '" + path + "'");
  {
    std::ifstream in(path, std::ios::binary);
    char magic[16] = {};
    in.read(magic, sizeof magic);
    if (in.gcount() != 16 || std::string(magic, 15) != "SQLite format 3") {
      throw LogError("experience log: '" + path +
                     "' is not an SQLite file (expected a navrl log written by navrl record)");
    }
  }
  if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    const std::string msg = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw LogError("experience log: cannot open '" + path + "': " + msg);
  }
  try {
    for (const char* table : {"schema", "metadata", "topics", "messages", "navrl_index"}) {
      Statement t(db_, std::string("SELECT count(*) FROM sqlite_master WHERE type='table' AND "
                                   "name='") +
                           table + "'");
      if (!t.step() || t.i64(0) != 1) {
        throw LogError("experience log: '" + path + "' has no table '" + table +
                       "' (expected the rosbag2 sqlite3 layout of navrl record)");
      }
    }
    Statement topics(db_, "SELECT id, name, type FROM topics ORDER BY id");
    while (topics.step()) topics_.push_back({topics.i64(0), topics.text(1), topics.text(2)});
    Statement first(db_, "SELECT coalesce(min(timestamp), 0) FROM messages");
    first.step();
    first_ns_ = first.i64(0);
  } catch (const LogError&) {
    sqlite3_close(db_);
    throw;
  } catch (const std::exception& e) {
    sqlite3_close(db_);
    throw LogError("experience log: '" + path + "': " + e.what());
  }
}

LogReader::~LogReader() { sqlite3_close(db_); }

std::uint64_t LogReader::for_each(const LogFilter& f,
                                  const std::function<bool(const LogMessage&)>& visit) const {
  std::string sql =
      "SELECT m.id, m.topic_id, m.timestamp, m.data, i.actor_id, i.policy_version, "
      "i.encoder_version, i.sequence_number FROM messages m JOIN navrl_index i ON "
      "i.message_id = m.id WHERE i.policy_version BETWEEN ? AND ? AND m.timestamp BETWEEN ? AND ?";
  if (!f.topic_suffixes.empty()) {
    std::string ids;
    for (const TopicInfo& t : topics_) {
      if (f.topic_suffixes.count(topic_suffix_of(t.name))) {
        ids += (ids.empty() ? "" : ",") + std::to_string(t.id);
      }
    }
    sql += " AND m.topic_id IN (" + ids + ")";
  }
  if (!f.actors.empty()) {
    std::string ids;
    for (std::int64_t a : f.actors) ids += (ids.empty() ? "" : ",") + std::to_string(a);
    sql += " AND i.actor_id IN (" + ids + ")";
  }
  sql += " ORDER BY m.timestamp, m.id";
  Statement s(db_, sql);
  // Messages without a policy version (-1) pass an unbounded version filter only.
  const bool unbounded = f.min_policy_version == std::numeric_limits<std::int64_t>::min() &&
                         f.max_policy_version == std::numeric_limits<std::int64_t>::max();
  sqlite3_bind_int64(s.s, 1,
                     unbounded ? std::numeric_limits<std::int64_t>::min()
                               : std::max<std::int64_t>(0, f.min_policy_version));
  sqlite3_bind_int64(s.s, 2, f.max_policy_version);
  auto ns_at = [&](double seconds) {
    if (seconds == -std::numeric_limits<double>::infinity())
      return std::numeric_limits<std::int64_t>::min();
    if (seconds == std::numeric_limits<double>::infinity())
      return std::numeric_limits<std::int64_t>::max();
    return first_ns_ + static_cast<std::int64_t>(seconds * 1e9);
  };
  sqlite3_bind_int64(s.s, 3, ns_at(f.from_s));
  sqlite3_bind_int64(s.s, 4, ns_at(f.to_s));
  std::uint64_t n = 0;
  LogMessage m;
  while (s.step()) {
    m.id = s.i64(0);
    m.topic_id = s.i64(1);
    m.timestamp_ns = s.i64(2);
    const auto* blob = static_cast<const std::uint8_t*>(sqlite3_column_blob(s.s, 3));
    m.data.assign(blob, blob + sqlite3_column_bytes(s.s, 3));
    m.index = {s.i64(4), s.i64(5), s.i64(6), s.i64(7)};
    ++n;
    if (!visit(m)) break;
  }
  return n;
}

LogSummary LogReader::summary() const {
  LogSummary out;
  out.file_bytes = fs::file_size(path_);
  Statement meta(db_, "SELECT metadata FROM metadata ORDER BY id LIMIT 1");
  if (meta.step()) out.metadata = meta.text(0);
  for (const TopicInfo& t : topics_) {
    Statement s(db_,
                "SELECT count(*), coalesce(sum(length(data)), 0) FROM messages WHERE topic_id = " +
                    std::to_string(t.id));
    s.step();
    out.topics.push_back(
        {t, static_cast<std::uint64_t>(s.i64(0)), static_cast<std::uint64_t>(s.i64(1))});
    out.messages += static_cast<std::uint64_t>(s.i64(0));
  }
  Statement span(db_,
                 "SELECT coalesce(min(timestamp), 0), coalesce(max(timestamp), 0) FROM messages");
  span.step();
  out.first_ns = span.i64(0);
  out.last_ns = span.i64(1);
  Statement actors(db_, "SELECT DISTINCT actor_id FROM navrl_index WHERE actor_id >= 0");
  while (actors.step()) out.actors.insert(actors.i64(0));
  Statement v(db_,
              "SELECT coalesce(min(nullif(policy_version, -1)), -1), coalesce(max(policy_version), "
              "-1), coalesce(min(nullif(encoder_version, -1)), -1), coalesce(max(encoder_version), "
              "-1) FROM navrl_index");
  v.step();
  out.min_policy_version = v.i64(0);
  out.max_policy_version = v.i64(1);
  out.min_encoder_version = v.i64(2);
  out.max_encoder_version = v.i64(3);
  return out;
}

}  // namespace navrl::log
