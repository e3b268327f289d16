#include "nets/depth_filter.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdint>

namespace navrl::nets {
namespace {

// IP-Basic treats values below this as empty (its 0.1 m out of 100 m, normalised).
constexpr float kEmpty = 1e-3f;

cv::Mat diamond_kernel_5() {
  // The 5x5 diamond of IP-Basic.
  return (cv::Mat_<std::uint8_t>(5, 5) << 0, 0, 1, 0, 0,  //
          0, 1, 1, 1, 0,                                  //
          1, 1, 1, 1, 1,                                  //
          0, 1, 1, 1, 0,                                  //
          0, 0, 1, 0, 0);
}

}  // namespace

void ip_basic(const float* depth, int width, int height, float* filtered,
              const IpBasicParams& params) {
  const cv::Mat in(height, width, CV_32F, const_cast<float*>(depth));
  // Invert: near obstacles become large so dilation grows them; no return becomes empty.
  cv::Mat d(height, width, CV_32F);
  for (int r = 0; r < height; ++r) {
    const float* src = in.ptr<float>(r);
    float* dst = d.ptr<float>(r);
    for (int c = 0; c < width; ++c) dst[c] = src[c] < 1.0f ? 1.0f - src[c] + kEmpty : 0.0f;
  }
  cv::dilate(d, d, diamond_kernel_5());
  cv::morphologyEx(d, d, cv::MORPH_CLOSE, cv::Mat::ones(5, 5, CV_8U));
  cv::Mat dilated;
  cv::dilate(d, dilated, cv::Mat::ones(7, 7, CV_8U));
  const cv::Mat empty = d < kEmpty;
  dilated.copyTo(d, empty);
  cv::medianBlur(d, d, 5);
  cv::Mat smooth;
  const double sigma_color = params.bilateral_sigma_color_m / params.max_range_m;
  cv::bilateralFilter(d, smooth, 5, sigma_color, params.bilateral_sigma_space_px);
  cv::Mat out(height, width, CV_32F, filtered);
  for (int r = 0; r < height; ++r) {
    const float* src = smooth.ptr<float>(r);
    float* dst = out.ptr<float>(r);
    for (int c = 0; c < width; ++c) {
      dst[c] = src[c] > kEmpty ? std::clamp(1.0f - (src[c] - kEmpty), 0.0f, 1.0f) : 1.0f;
    }
  }
}

void edge_mask(const float* filtered, int width, int height, float* mask) {
  const cv::Mat f(height, width, CV_32F, const_cast<float*>(filtered));
  cv::Mat u8;
  f.convertTo(u8, CV_8U, 255.0);
  cv::Mat edges;
  cv::Canny(u8, edges, 30, 90);
  cv::Mat blurred;
  cv::GaussianBlur(edges, blurred, cv::Size(5, 5), 1.5);
  cv::Mat out(height, width, CV_32F, mask);
  const cv::Mat on = blurred > 0;
  out.setTo(0.0f);
  out.setTo(1.0f, on);
}

}  // namespace navrl::nets
