#include "messages/weights_codec.h"

#include <gtest/gtest.h>

#include <numeric>

namespace navrl::messages {
namespace {

WeightsExpectation expect_policy(std::uint64_t max_bytes = 1 << 20) {
  WeightsExpectation e;
  e.run_id = "run-w";
  e.kind = msg::POLICY;
  e.architecture = "actor_critic/77-256-128-64-3";
  e.max_bytes = max_bytes;
  return e;
}

msg::Weights sample(std::uint64_t version, std::size_t bytes = 4096) {
  std::vector<std::uint8_t> blob(bytes);
  std::iota(blob.begin(), blob.end(), static_cast<std::uint8_t>(version));
  return make_weights("run-w", msg::POLICY, version, "actor_critic/77-256-128-64-3",
                      std::move(blob));
}

bool contains(const std::string& s, const char* part) { return s.find(part) != std::string::npos; }

TEST(WeightsCodec, RoundTripIsExact) {
  const msg::Weights w = sample(3);
  const auto bytes = weights_to_bytes(w);
  const msg::Weights back = weights_from_bytes(bytes, expect_policy());
  EXPECT_TRUE(back == w);
  EXPECT_EQ(back.blob(), w.blob());
  EXPECT_EQ(check_weights(w, expect_policy()), "");
}

TEST(WeightsCodec, FlippedBlobByteIsDetected) {
  msg::Weights w = sample(3);
  w.blob()[1000] ^= 0x01;
  EXPECT_TRUE(contains(check_weights(w, expect_policy()), "SHA-256 mismatch"));
}

TEST(WeightsCodec, FlippedHeaderFieldsAreDetected) {
  // The digest covers every field, not only the blob.
  msg::Weights w = sample(3);
  w.version(4);
  EXPECT_TRUE(contains(check_weights(w, expect_policy()), "SHA-256"));
  w = sample(3);
  w.stamp_ns(w.stamp_ns() + 1);
  EXPECT_TRUE(contains(check_weights(w, expect_policy()), "SHA-256"));
  w = sample(3);
  w.sha256()[0] ^= 0x80;
  EXPECT_TRUE(contains(check_weights(w, expect_policy()), "SHA-256"));
}

TEST(WeightsCodec, TheIssuingLearnerIsPartOfTheDigest) {
  const LearnerIdentity learner{"01.0f.aa.bb|0.0.1.c1", 1234};
  std::vector<std::uint8_t> blob(64, 7);
  const msg::Weights w = make_weights("run-w", msg::POLICY, 3, "actor_critic/77-256-128-64-3",
                                      std::move(blob), learner);
  EXPECT_EQ(learner_of(w), learner);
  EXPECT_EQ(check_weights(w, expect_policy()), "");
  msg::Weights forged = w;
  forged.learner_guid("01.0f.cc.dd|0.0.1.c1");
  EXPECT_TRUE(contains(check_weights(forged, expect_policy()), "SHA-256"));
  forged = w;
  forged.learner_epoch(1235);
  EXPECT_TRUE(contains(check_weights(forged, expect_policy()), "SHA-256"));
  forged = w;
  set_learner(forged, {});  // stripped of its identity
  EXPECT_TRUE(contains(check_weights(forged, expect_policy()), "SHA-256"));
}

TEST(WeightsCodec, EveryFlippedByteOfTheEncodingIsDetectedOrHarmless) {
  // Flip each byte of the CDR encoding of a small message. Each flip must either be
  // rejected or decode to exactly the original (CDR alignment padding, string terminators
  // and the unused encapsulation option bytes carry no information; the empty learner_guid
  // adds a terminator and the padding before learner_epoch: 18 such bytes here).
  const msg::Weights w = sample(2, 64);
  const auto bytes = weights_to_bytes(w);
  int harmless = 0;
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    auto flipped = bytes;
    flipped[i] ^= 0x10;
    try {
      const msg::Weights got = weights_from_bytes(flipped, expect_policy());
      EXPECT_TRUE(got == w) << "byte " << i << " changed the message undetected";
      ++harmless;
    } catch (const WeightsError&) {
    }
  }
  EXPECT_LE(harmless, 18) << "too many bytes without effect in " << bytes.size();
}

TEST(WeightsCodec, TruncationIsDetected) {
  const auto bytes = weights_to_bytes(sample(3));
  for (std::size_t keep : {std::size_t{0}, std::size_t{3}, bytes.size() / 2, bytes.size() - 1}) {
    std::vector<std::uint8_t> cut(bytes.begin(), bytes.begin() + keep);
    EXPECT_THROW(weights_from_bytes(cut, expect_policy()), WeightsError) << keep;
  }
  msg::Weights w = sample(3);
  w.blob().resize(100);  // blob shorter than its header says
  EXPECT_TRUE(contains(check_weights(w, expect_policy()), "truncated"));
}

TEST(WeightsCodec, OversizedBlobIsRejected) {
  const msg::Weights big = sample(3, 8192);
  EXPECT_TRUE(contains(check_weights(big, expect_policy(4096)), "exceeds the limit"));
  try {
    weights_from_bytes(weights_to_bytes(sample(3, 200000)), expect_policy(1024));
    FAIL();
  } catch (const WeightsError& e) {
    EXPECT_TRUE(contains(e.what(), "exceeds the limit"));
  }
}

TEST(WeightsCodec, WrongRunKindOrArchitectureIsRejected) {
  WeightsExpectation e = expect_policy();
  e.run_id = "other";
  EXPECT_TRUE(contains(check_weights(sample(1), e), "expected run 'other'"));
  e = expect_policy();
  e.kind = msg::ENCODER;
  EXPECT_TRUE(contains(check_weights(sample(1), e), "expected 'encoder'"));
  e = expect_policy();
  e.architecture = "actor_critic/other";
  EXPECT_TRUE(contains(check_weights(sample(1), e), "expected 'actor_critic/other'"));
}

TEST(WeightsSlot, KeepsPreviousWeightsOnBadOrStaleSample) {
  WeightsSlot slot(expect_policy());
  EXPECT_FALSE(slot.has_weights());
  EXPECT_EQ(slot.offer(sample(2)), WeightsSlot::Offer::kAccepted);
  const auto good_blob = slot.current().blob();

  msg::Weights tampered = sample(3);
  tampered.blob()[0] ^= 0xff;
  EXPECT_EQ(slot.offer(std::move(tampered)), WeightsSlot::Offer::kRejected);
  EXPECT_TRUE(contains(slot.last_error(), "SHA-256"));
  EXPECT_EQ(slot.version(), 2u);
  EXPECT_EQ(slot.current().blob(), good_blob);

  EXPECT_EQ(slot.offer(sample(1)), WeightsSlot::Offer::kStale);
  EXPECT_EQ(slot.version(), 2u);
  EXPECT_EQ(slot.offer(sample(4)), WeightsSlot::Offer::kAccepted);
  EXPECT_EQ(slot.version(), 4u);
  EXPECT_EQ(slot.rejected(), 1u);
  EXPECT_EQ(slot.stale(), 1u);
}

TEST(WeightsSlot, AnyVersionAcceptsTheFirstWeightsOfANewlyFollowedLearner) {
  WeightsSlot slot(expect_policy());
  EXPECT_EQ(slot.offer(sample(9)), WeightsSlot::Offer::kAccepted);
  EXPECT_EQ(slot.offer(sample(2)), WeightsSlot::Offer::kStale);
  EXPECT_EQ(slot.offer(sample(2), /*any_version=*/true), WeightsSlot::Offer::kAccepted);
  EXPECT_EQ(slot.version(), 2u);
  // Still only intact weights.
  msg::Weights tampered = sample(1);
  tampered.blob()[0] ^= 0xff;
  EXPECT_EQ(slot.offer(std::move(tampered), true), WeightsSlot::Offer::kRejected);
  EXPECT_EQ(slot.version(), 2u);
}

}  // namespace
}  // namespace navrl::messages
