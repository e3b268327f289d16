#include "actors/learner_follower.h"

namespace navrl::actors {

bool LearnerFollower::silent_since(Clock::time_point t, Clock::time_point now) const {
  return silence_s_ > 0 && now - t > std::chrono::duration<double>(silence_s_);
}

LearnerFollower::Verdict LearnerFollower::check(Stream stream, const Identity& from,
                                                std::uint64_t number, std::uint64_t last,
                                                Clock::time_point now) const {
  if (!following_) return Verdict::kFresh;
  if (from != followed_) {
    return silent_since(last_accepted_, now) ? Verdict::kFresh : Verdict::kOtherLearner;
  }
  const std::optional<Clock::time_point>& heard = stream_accepted_[stream];
  if (!heard) return Verdict::kFresh;
  if (number > last && number - last > kMaxLead) {
    return silent_since(*heard, now) ? Verdict::kFresh : Verdict::kTooFarAhead;
  }
  return Verdict::kNext;
}

void LearnerFollower::accepted(Stream stream, const Identity& from, Clock::time_point now) {
  if (!following_ || from != followed_) {
    following_ = true;
    followed_ = from;
    stream_accepted_.fill(std::nullopt);
  }
  last_accepted_ = now;
  stream_accepted_[stream] = now;
}

double LearnerFollower::silent_s(Clock::time_point now) const {
  return following_ ? std::chrono::duration<double>(now - last_accepted_).count() : 0.0;
}

}  // namespace navrl::actors
