#pragma once
// Which learner an actor obeys (issue #15). Without DDS Security anyone on the domain can
// publish control and weights for a run; each such sample names the learner that issued
// it (messages/learner_identity.h), and the actor follows one learner: the first it hears
// from. Samples of any other learner are refused until the followed one has been silent
// for `silence_s` (actor.reconnect_after_s); then the next learner heard is followed, so a
// restarted or resumed learner takes over and its numbering starts afresh.
//
// Within the followed learner's samples, a number (control sequence number, weights
// version) more than kMaxLead ahead of the last one accepted on its stream is refused too:
// accepted, one such sample would make every later real one look old. A stream that
// accepted nothing for `silence_s` starts afresh instead, so a learner that really moved on
// that far while this actor was cut off is followed again.
//
// DDS-free and passive: the actor asks check() about each sample it took and reports the
// ones it applied with accepted().

#include <array>
#include <chrono>
#include <cstdint>
#include <optional>

#include "messages/learner_identity.h"

namespace navrl::actors {

// Control sequence numbers and weights versions both rise by one per broadcast, and a
// learner broadcasts at most about once per iteration (0.2-1 s at the fast preset). An
// actor that still hears its learner misses far fewer than 1000 of them (KEEP_LAST 1
// delivers the newest after a gap); 1000 ahead is a forged or corrupt number.
inline constexpr std::uint64_t kMaxLead = 1000;

class LearnerFollower {
 public:
  using Clock = std::chrono::steady_clock;
  using Identity = messages::LearnerIdentity;

  // Streams with a numbering of their own.
  enum Stream { kControl, kPolicy, kEncoder, kNumStreams };
  enum class Verdict {
    kNext,          // from the followed learner, within kMaxLead of the last accepted number:
                    // apply it if it is newer
    kFresh,         // apply it whatever its number: the stream's numbering starts here (the
                    // first sample of a learner, or of a stream that was silent)
    kOtherLearner,  // from a learner other than the one followed: refuse it
    kTooFarAhead,   // more than kMaxLead ahead of the last accepted number: refuse it
  };

  // silence_s <= 0: never follow another learner, never start a stream afresh.
  explicit LearnerFollower(double silence_s) : silence_s_(silence_s) {}

  // What to do with a sample of `stream` from `from`, numbered `number`, when the last
  // number accepted on that stream is `last`.
  Verdict check(Stream stream, const Identity& from, std::uint64_t number, std::uint64_t last,
                Clock::time_point now) const;
  // The actor applied a sample that check() let through: `from` is followed from now on.
  void accepted(Stream stream, const Identity& from, Clock::time_point now);

  bool following() const { return following_; }
  const Identity& followed() const { return followed_; }
  // The followed learner has been silent longer than the limit: another may be followed.
  bool silent(Clock::time_point now) const {
    return following_ && silent_since(last_accepted_, now);
  }
  Clock::time_point last_accepted() const { return last_accepted_; }
  // Seconds since the followed learner's last accepted sample (0 before any).
  double silent_s(Clock::time_point now) const;
  double silence_limit_s() const { return silence_s_; }

 private:
  bool silent_since(Clock::time_point t, Clock::time_point now) const;

  double silence_s_;
  bool following_ = false;
  Identity followed_;
  Clock::time_point last_accepted_{};  // any stream of the followed learner
  // Per stream: the followed learner's last accepted sample (none since it was followed).
  std::array<std::optional<Clock::time_point>, kNumStreams> stream_accepted_{};
};

}  // namespace navrl::actors
