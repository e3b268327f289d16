#pragma once
// The weights codec: how a network blob travels and is accepted (DESIGN.md §8).
//
// A Weights message carries version, kind, architecture, blob, the issuing learner and a
// SHA-256 over every other field (run id, kind, version, architecture, stamp, blob size,
// blob, learner), so a flipped byte anywhere is detected, not only in the blob. A receiver
// accepts a sample only if it is for its run, of the expected kind and architecture, no
// larger than the limit, whole (blob_size == blob length), intact (hash) and newer than
// what it has. A rejected sample leaves the current weights untouched. Which learner a
// receiver takes weights from is its own rule (actors/learner_follower.h).

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "messages/learner_identity.h"
#include "util/hash.h"
#include "weights.h"

namespace navrl::messages {

// What a receiver expects of a weights sample.
struct WeightsExpectation {
  std::string run_id;
  msg::WeightsKind kind = msg::POLICY;
  std::string architecture;  // "" accepts any architecture
  std::uint64_t max_bytes = 256ULL << 20;
};

// A malformed weights blob in a file or byte buffer (setup-time boundary).
class WeightsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

const char* kind_name(msg::WeightsKind kind);

// Builds a sealed message: blob_size, stamp, the issuing learner and sha256 filled in.
msg::Weights make_weights(const std::string& run_id, msg::WeightsKind kind, std::uint64_t version,
                          const std::string& architecture, std::vector<std::uint8_t> blob,
                          const LearnerIdentity& issuer = {});
Sha256 weights_digest(const msg::Weights& w);
// "" if `w` meets `expect` and is intact; else the reason, naming what was wrong.
std::string check_weights(const msg::Weights& w, const WeightsExpectation& expect);

// The message as bytes (its CDR encoding), e.g. for files; and back, fully checked.
std::vector<std::uint8_t> weights_to_bytes(const msg::Weights& w);
msg::Weights weights_from_bytes(const std::vector<std::uint8_t>& bytes,
                                const WeightsExpectation& expect);

// The newest accepted weights of one kind. Receivers hand every sample to offer().
class WeightsSlot {
 public:
  enum class Offer { kAccepted, kRejected, kStale };

  explicit WeightsSlot(WeightsExpectation expect) : expect_(std::move(expect)) {}
  // Accepts `w` if valid and newer than the current version (with `any_version`: of any
  // version, the first of a newly followed learner, whose numbering is its own); otherwise
  // keeps the current weights and records why (last_error()).
  Offer offer(msg::Weights&& w, bool any_version = false);

  bool has_weights() const { return version_ > 0; }
  std::uint64_t version() const { return version_; }
  const msg::Weights& current() const { return current_; }
  std::uint64_t rejected() const { return rejected_; }
  std::uint64_t stale() const { return stale_; }
  const std::string& last_error() const { return last_error_; }

 private:
  WeightsExpectation expect_;
  msg::Weights current_;
  std::uint64_t version_ = 0;
  std::uint64_t rejected_ = 0;
  std::uint64_t stale_ = 0;
  std::string last_error_;
};

}  // namespace navrl::messages
