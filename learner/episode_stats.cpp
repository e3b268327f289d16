#include "learner/episode_stats.h"

#include <sstream>
#include <stdexcept>

#include "messages/episode_outcome.h"

namespace navrl::learner {

void EpisodeWindow::add(const EpisodeRecord& r) {
  records_.push_back(r);
  while (records_.size() > capacity_) records_.pop_front();
}

OutcomeRates EpisodeWindow::rates() const {
  OutcomeRates o;
  o.episodes = records_.size();
  if (records_.empty()) return o;
  for (const EpisodeRecord& r : records_) {
    o.timeout += r.outcome == sim::Outcome::kTimeout;
    o.collision += r.outcome == sim::Outcome::kCollision;
    o.out_of_bounds += r.outcome == sim::Outcome::kOutOfBounds;
    o.goal_reached += r.goal_reached;
    o.mean_return += r.episode_return;
    o.mean_length += r.length_steps;
    o.mean_final_distance += r.final_goal_distance_m;
  }
  const double n = static_cast<double>(records_.size());
  for (double* v : {&o.timeout, &o.collision, &o.out_of_bounds, &o.goal_reached, &o.mean_return,
                    &o.mean_length, &o.mean_final_distance}) {
    *v /= n;
  }
  return o;
}

std::string EpisodeWindow::serialize() const {
  std::ostringstream os;
  os << std::hexfloat << records_.size() << '\n';
  for (const EpisodeRecord& r : records_) {
    os << r.level << ' ' << static_cast<int>(messages::to_message(r.outcome)) << ' '
       << r.goal_reached << ' ' << r.episode_return << ' ' << r.length_steps << ' '
       << r.final_goal_distance_m << '\n';
  }
  return os.str();
}

void EpisodeWindow::restore(const std::string& text) {
  std::istringstream is(text);
  std::size_t n = 0;
  if (!(is >> n)) throw std::runtime_error("episode window record: no count");
  records_.clear();
  for (std::size_t i = 0; i < n; ++i) {
    EpisodeRecord r;
    int outcome = 0;
    std::string ret, dist;
    std::optional<sim::Outcome> o;
    if (!(is >> r.level >> outcome >> r.goal_reached >> ret >> r.length_steps >> dist) ||
        !(o = messages::from_message(static_cast<msg::EpisodeOutcome>(outcome)))) {
      throw std::runtime_error("episode window record " + std::to_string(i) + " is malformed");
    }
    r.outcome = *o;
    r.episode_return = std::strtod(ret.c_str(), nullptr);
    r.final_goal_distance_m = std::strtod(dist.c_str(), nullptr);
    add(r);
  }
}

Curriculum::Curriculum(int level, int max_level, std::string metric, double threshold,
                       std::size_t window)
    : level_(level),
      max_level_(max_level),
      metric_(std::move(metric)),
      threshold_(threshold),
      window_(window) {}

void Curriculum::add(const EpisodeRecord& r) {
  if (r.level != level_) return;
  window_.add(r);
  ++added_;
}

double Curriculum::success_rate() const {
  const OutcomeRates o = window_.rates();
  return metric_ == "timeout" ? o.timeout : o.goal_reached;
}

bool Curriculum::passed() const { return window_.full() && success_rate() >= threshold_; }

bool Curriculum::promote() {
  if (level_ >= max_level_) return false;
  set_level(level_ + 1);
  return true;
}

bool Curriculum::failing(double threshold) const {
  return threshold > 0 && window_.full() && success_rate() < threshold;
}

bool Curriculum::demote() {
  if (level_ <= 0) return false;
  set_level(level_ - 1);
  return true;
}

void Curriculum::set_level(int level) {
  level_ = level;
  window_.clear();
  added_ = 0;
}

}  // namespace navrl::learner

namespace navrl::learner {

std::string Curriculum::serialize() const {
  return std::to_string(level_) + "\n" + window_.serialize();
}

void Curriculum::restore(const std::string& text) {
  const std::size_t nl = text.find('\n');
  if (nl == std::string::npos) throw std::runtime_error("curriculum record: no level");
  level_ = std::stoi(text.substr(0, nl));
  window_.restore(text.substr(nl + 1));
}

}  // namespace navrl::learner
