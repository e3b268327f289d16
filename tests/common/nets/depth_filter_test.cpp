#include "nets/depth_filter.h"

#include <gtest/gtest.h>

#include <vector>

namespace navrl::nets {
namespace {

constexpr int kW = 64, kH = 48;

std::vector<float> image(float background) { return std::vector<float>(kW * kH, background); }
float& at(std::vector<float>& img, int r, int c) {
  return img[static_cast<std::size_t>(r) * kW + c];
}

TEST(IpBasic, FillsHolesInsideAnObstacle) {
  // A wall at 0.3 filling the image, with a 3x3 no-return hole: the hole takes the wall's
  // depth (closing + fill), within the bilateral filter's smoothing.
  auto img = image(0.3f);
  for (int r = 20; r < 23; ++r) {
    for (int c = 30; c < 33; ++c) at(img, r, c) = 1.0f;
  }
  std::vector<float> out(img.size());
  ip_basic(img.data(), kW, kH, out.data());
  for (int r = 20; r < 23; ++r) {
    for (int c = 30; c < 33; ++c) EXPECT_NEAR(at(out, r, c), 0.3f, 0.01f) << r << "," << c;
  }
}

TEST(IpBasic, DilatesThinStructures) {
  // A 1-pixel pole at 0.2 in front of nothing: after the 5x5 diamond dilation and the 7x7
  // fill it is several pixels wide, so the VAE target keeps it visible.
  auto img = image(1.0f);
  for (int r = 5; r < 43; ++r) at(img, r, 32) = 0.2f;
  std::vector<float> out(img.size());
  ip_basic(img.data(), kW, kH, out.data());
  int width = 0;
  for (int c = 0; c < kW; ++c) width += at(out, 24, c) < 0.5f ? 1 : 0;
  EXPECT_GE(width, 5);
  EXPECT_NEAR(at(out, 24, 32), 0.2f, 0.02f);
  // Far from it, no return stays no return.
  EXPECT_FLOAT_EQ(at(out, 24, 5), 1.0f);
}

TEST(IpBasic, KeepsNearerObstacleInFront) {
  // Inverted convention: where a near (0.1) and a far (0.6) surface meet, dilation favours
  // the near one, growing the closer obstacle.
  auto img = image(0.6f);
  for (int r = 0; r < kH; ++r) {
    for (int c = 0; c < 32; ++c) at(img, r, c) = 0.1f;
  }
  std::vector<float> out(img.size());
  ip_basic(img.data(), kW, kH, out.data());
  EXPECT_NEAR(at(out, 24, 32), 0.1f, 0.02f);  // the boundary column moved to the near side
  EXPECT_NEAR(at(out, 24, 50), 0.6f, 0.02f);
}

TEST(EdgeMask, MarksObstacleBordersOnly) {
  auto img = image(1.0f);
  for (int r = 14; r < 34; ++r) {
    for (int c = 20; c < 44; ++c) at(img, r, c) = 0.2f;
  }
  std::vector<float> mask(img.size());
  edge_mask(img.data(), kW, kH, mask.data());
  EXPECT_EQ(at(mask, 14, 30), 1.0f);  // top border
  EXPECT_EQ(at(mask, 24, 20), 1.0f);  // left border
  EXPECT_EQ(at(mask, 24, 32), 0.0f);  // inside
  EXPECT_EQ(at(mask, 2, 2), 0.0f);    // background
}

}  // namespace
}  // namespace navrl::nets
