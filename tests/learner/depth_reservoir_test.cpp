// The depth reservoir: Algorithm R keeps a uniform sample of everything offered, sampling
// normalises by the frames' range, and the checkpoint state round-trips or is refused.
#include "learner/depth_reservoir.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace navrl::learner {
namespace {

constexpr std::size_t kPixels = 4;

std::vector<std::uint16_t> frame(std::uint16_t value) {
  return std::vector<std::uint16_t>(kPixels, value);
}

TEST(DepthReservoir, KeepsEveryFrameUntilFullWithoutDrawing) {
  DepthReservoir r(3, kPixels);
  std::mt19937_64 rng(1), untouched(1);
  for (std::uint16_t v = 1; v <= 3; ++v) r.add(frame(v).data(), 10000, rng);
  EXPECT_EQ(r.size(), 3u);
  EXPECT_EQ(r.seen(), 3u);
  for (std::size_t k = 0; k < 3; ++k) EXPECT_EQ(r.frame(k)[0], k + 1);
  EXPECT_EQ(rng, untouched) << "no random draw while there is room";
}

TEST(DepthReservoir, EveryFrameOfAStreamIsKeptWithEqualChance) {
  // Algorithm R: after n = 20 frames into 5 slots each frame is kept with p = 5/20 = 0.25.
  // Over 4000 trials a frame's count is Binomial(4000, 0.25): mean 1000, sd 27.4; 5 sd
  // (137) bounds every one of the 20 counts with a false-failure chance below 1e-5.
  constexpr int kFrames = 20, kSlots = 5, kTrials = 4000;
  std::vector<int> kept(kFrames, 0);
  std::mt19937_64 rng(7);
  for (int t = 0; t < kTrials; ++t) {
    DepthReservoir r(kSlots, kPixels);
    for (int f = 0; f < kFrames; ++f) r.add(frame(static_cast<std::uint16_t>(f)).data(), 1000, rng);
    ASSERT_EQ(r.size(), static_cast<std::size_t>(kSlots));
    for (std::size_t k = 0; k < r.size(); ++k) ++kept[r.frame(k)[0]];
  }
  for (int f = 0; f < kFrames; ++f) EXPECT_NEAR(kept[f], 1000, 137) << "frame " << f;
}

TEST(DepthReservoir, SamplesAreNormalisedByTheRangeAndClippedAtOne) {
  DepthReservoir r(2, kPixels);
  std::mt19937_64 rng(3);
  std::vector<std::uint16_t> f = {0, 2500, 10000, 12000};  // mm; 12 m beyond the 10 m range
  r.add(f.data(), 10000, rng);
  std::vector<float> out(2 * kPixels);
  r.sample(2, rng, out.data());
  for (int i = 0; i < 2; ++i) {
    EXPECT_FLOAT_EQ(out[i * kPixels + 0], 0.0f);
    EXPECT_FLOAT_EQ(out[i * kPixels + 1], 0.25f);
    EXPECT_FLOAT_EQ(out[i * kPixels + 2], 1.0f);
    EXPECT_FLOAT_EQ(out[i * kPixels + 3], 1.0f);
  }
  DepthReservoir empty(2, kPixels);
  EXPECT_THROW(empty.sample(1, rng, out.data()), std::logic_error);
}

TEST(DepthReservoir, StateRoundTripsAndBadStateIsRefused) {
  DepthReservoir a(4, kPixels);
  std::mt19937_64 rng(5);
  for (std::uint16_t v = 0; v < 9; ++v) a.add(frame(v).data(), 8000, rng);
  DepthReservoir b(4, kPixels);
  b.restore(a.size(), a.seen(), a.range_mm(), a.frame_bytes(), "test");
  EXPECT_EQ(b.size(), a.size());
  EXPECT_EQ(b.seen(), 9u);
  EXPECT_EQ(b.range_mm(), 8000);
  EXPECT_EQ(b.frame_bytes(), a.frame_bytes());
  // Both draw the same from equal RNGs afterwards.
  std::mt19937_64 ra(9), rb(9);
  a.add(frame(100).data(), 8000, ra);
  b.add(frame(100).data(), 8000, rb);
  EXPECT_EQ(a.frame_bytes(), b.frame_bytes());

  std::vector<std::uint8_t> short_bytes = a.frame_bytes();
  short_bytes.pop_back();
  EXPECT_THROW(b.restore(a.size(), a.seen(), 8000, short_bytes, "ck"), std::runtime_error);
  EXPECT_THROW(b.restore(4, 3, 8000, a.frame_bytes(), "ck"), std::runtime_error);  // seen < kept
  EXPECT_THROW(b.restore(4, 10, 0, a.frame_bytes(), "ck"), std::runtime_error);    // no range
}

}  // namespace
}  // namespace navrl::learner
