#include "messages/weights_codec.h"

#include <algorithm>

#include "messages/cdr.h"
#include "util/clock.h"
#include "weightsPubSubTypes.h"

namespace navrl::messages {
namespace {

template <class T>
void hash_pod(Sha256Builder& h, T v) {
  h.update(&v, sizeof v);  // little-endian hosts only, like the rest of navrl
}

void hash_string(Sha256Builder& h, const std::string& s) {
  hash_pod<std::uint64_t>(h, s.size());
  h.update(s.data(), s.size());
}

std::string mib(std::uint64_t bytes) {
  return std::to_string(bytes) + " bytes (" + std::to_string(bytes >> 20) + " MiB)";
}
}  // namespace

const char* kind_name(msg::WeightsKind kind) {
  switch (kind) {
    case msg::POLICY:
      return "policy";
    case msg::ENCODER:
      return "encoder";
  }
  return "unknown";
}

Sha256 weights_digest(const msg::Weights& w) {
  Sha256Builder h;
  hash_string(h, w.run_id());
  hash_pod<std::uint32_t>(h, static_cast<std::uint32_t>(w.kind()));
  hash_pod(h, w.version());
  hash_string(h, w.architecture());
  hash_pod(h, w.stamp_ns());
  hash_pod(h, w.blob_size());
  hash_pod<std::uint64_t>(h, w.blob().size());
  h.update(w.blob().data(), w.blob().size());
  // The issuing learner, when the sample names one: weights written before it was part of
  // the message (older experience logs) hash as they did.
  if (!w.learner_guid().empty() || w.learner_epoch() != 0) {
    hash_string(h, w.learner_guid());
    hash_pod(h, w.learner_epoch());
  }
  return h.finish();
}

msg::Weights make_weights(const std::string& run_id, msg::WeightsKind kind, std::uint64_t version,
                          const std::string& architecture, std::vector<std::uint8_t> blob,
                          const LearnerIdentity& issuer) {
  msg::Weights w;
  w.run_id(run_id);
  w.kind(kind);
  w.version(version);
  w.architecture(architecture);
  w.stamp_ns(steady_ns());
  w.blob_size(blob.size());
  w.blob(std::move(blob));
  set_learner(w, issuer);
  w.sha256(weights_digest(w));
  return w;
}

std::string check_weights(const msg::Weights& w, const WeightsExpectation& expect) {
  if (w.run_id() != expect.run_id) {
    return "weights for run '" + w.run_id() + "', expected run '" + expect.run_id + "'";
  }
  if (w.kind() != msg::POLICY && w.kind() != msg::ENCODER) {
    return "unknown weights kind " + std::to_string(static_cast<std::uint32_t>(w.kind()));
  }
  if (w.kind() != expect.kind) {
    return std::string("weights of kind '") + kind_name(w.kind()) + "', expected '" +
           kind_name(expect.kind) + "'";
  }
  if (w.blob().size() > expect.max_bytes || w.blob_size() > expect.max_bytes) {
    return "weights blob of " + mib(std::max<std::uint64_t>(w.blob().size(), w.blob_size())) +
           " exceeds the limit of " + mib(expect.max_bytes) + " (dds.weights_max_bytes)";
  }
  if (w.blob_size() != w.blob().size()) {
    return "truncated weights: blob has " + std::to_string(w.blob().size()) +
           " bytes, header says " + std::to_string(w.blob_size());
  }
  if (w.version() == 0) return "weights version 0 (versions start at 1)";
  if (!expect.architecture.empty() && w.architecture() != expect.architecture) {
    return "weights for architecture '" + w.architecture() + "', expected '" + expect.architecture +
           "'";
  }
  if (weights_digest(w) != w.sha256()) {
    return "weights SHA-256 mismatch (corrupted or tampered), got " + to_hex(w.sha256());
  }
  return "";
}

std::vector<std::uint8_t> weights_to_bytes(const msg::Weights& w) {
  return to_cdr<msg::WeightsPubSubType>(w);
}

msg::Weights weights_from_bytes(const std::vector<std::uint8_t>& bytes,
                                const WeightsExpectation& expect) {
  // A CDR-encoded message is its blob plus a few hundred bytes of header.
  constexpr std::uint64_t kHeaderAllowance = 64 * 1024;
  if (bytes.size() > expect.max_bytes + kHeaderAllowance) {
    throw WeightsError("weights: " + mib(bytes.size()) + " exceeds the limit of " +
                       mib(expect.max_bytes));
  }
  msg::Weights w;
  if (!from_cdr<msg::WeightsPubSubType>(bytes.data(), bytes.size(), w)) {
    throw WeightsError("weights: " + std::to_string(bytes.size()) +
                       " bytes are not a weights message (truncated or not navrl weights)");
  }
  if (const std::string why = check_weights(w, expect); !why.empty()) {
    throw WeightsError("weights: " + why);
  }
  return w;
}

WeightsSlot::Offer WeightsSlot::offer(msg::Weights&& w, bool any_version) {
  if (std::string why = check_weights(w, expect_); !why.empty()) {
    ++rejected_;
    last_error_ = std::move(why);
    return Offer::kRejected;
  }
  if (!any_version && w.version() <= version_) {
    ++stale_;
    last_error_ = "stale weights version " + std::to_string(w.version()) + " (have " +
                  std::to_string(version_) + ")";
    return Offer::kStale;
  }
  version_ = w.version();
  current_ = std::move(w);
  return Offer::kAccepted;
}

}  // namespace navrl::messages
