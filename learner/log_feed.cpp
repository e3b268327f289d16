#include "learner/log_feed.h"

#include <iostream>

#include "log/experience_log.h"
#include "log/log_topics.h"
#include "messages/cdr.h"
#include "weightsPubSubTypes.h"

namespace navrl::learner {

LogFeed::LogFeed(const std::string& path) {
  const log::LogReader reader(path);
  std::map<std::int64_t, std::string> suffix;
  for (const log::TopicInfo& t : reader.topics()) {
    suffix[t.id] = log::topic_suffix_of(t.name);
    if (suffix[t.id] == dds::topic_suffix(dds::TopicKind::kExperience)) {
      try {
        log::check_recorded_type("experience log '" + path + "'", t.name, t.type,
                                 dds::TopicKind::kExperience);
      } catch (const std::invalid_argument& e) {
        throw log::LogError(e.what());
      }
    }
    const auto a = t.name.find('/'), b = t.name.rfind('/');
    if (run_id_.empty() && a != std::string::npos && a < b)
      run_id_ = t.name.substr(a + 1, b - a - 1);
  }
  log::LogFilter f;
  f.topic_suffixes = {"experience", "episode_end", "depth", "weights"};
  msg::Weights w;
  reader.for_each(f, [&](const log::LogMessage& m) {
    const std::string& s = suffix[m.topic_id];
    const std::uint8_t* d = m.data.data();
    const std::size_t n = m.data.size();
    bool ok = true;
    if (s == "experience") {
      chunks_.emplace_back();
      ok = messages::from_cdr<msg::ExperienceChunkV2PubSubType>(d, n, chunks_.back());
      if (!ok) chunks_.pop_back();
    } else if (s == "episode_end") {
      episodes_.emplace_back();
      ok = messages::from_cdr<msg::EpisodeEndPubSubType>(d, n, episodes_.back());
      if (!ok) episodes_.pop_back();
    } else if (s == "depth") {
      frames_.emplace_back();
      ok = messages::from_cdr<msg::DepthFramePubSubType>(d, n, frames_.back());
      if (!ok) frames_.pop_back();
    } else if (s == "weights") {
      ok = messages::from_cdr<msg::WeightsPubSubType>(d, n, w);
      if (ok && w.kind() == msg::POLICY) {
        policy_[w.version()] = sha256(w.blob().data(), w.blob().size());
      }
    }
    malformed_ += !ok;
    return true;
  });
  if (run_id_.empty()) throw log::LogError("experience log '" + path + "' has no navrl topics");
}

void LogFeed::deliver(std::uint64_t version, bool sync, const Sink& sink) {
  auto take = [version](auto& queue, auto&& use) {
    for (auto it = queue.begin(); it != queue.end();) {
      if (it->policy_version() > version + 2) break;
      if (it->policy_version() <= version) {
        use(*it);
        it = queue.erase(it);
      } else {
        ++it;
      }
    }
  };
  take(episodes_, sink.episode);
  take(frames_, sink.frame);
  if (sync) {
    take(chunks_, sink.chunk);
    return;
  }
  while (!chunks_.empty() && sink.wants_more()) {
    sink.chunk(chunks_.front());
    chunks_.pop_front();
  }
}

std::uint64_t LogFeed::oldest_chunk_version() const {
  std::uint64_t v = 0;
  for (const msg::ExperienceChunkV2& c : chunks_) {
    if (v == 0 || c.policy_version() < v) v = c.policy_version();
  }
  return v;
}

void LogFeed::compare(std::uint64_t version, std::uint64_t iteration,
                      const std::vector<std::uint8_t>& blob) {
  const auto it = policy_.find(version);
  if (it == policy_.end()) return;
  const bool same = sha256(blob.data(), blob.size()) == it->second;
  ++compared_;
  matched_ += same;
  if (!same && first_divergence_ == 0) {
    first_divergence_ = iteration;
    std::cerr << "learner: from log: policy v" << version << " after iteration " << iteration
              << " differs from the recorded one (first divergence)\n";
  }
}

}  // namespace navrl::learner
