// The encoder as a cv::dnn graph built layer by layer from the folded weights: the portable
// fast path (any x86-64), used where AVX-512 is missing. OpenCV's CPU kernels dispatch to
// AVX2/AVX-512 at run time and its net keeps weights packed and buffers allocated between
// calls.
#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/dnn.hpp>

#include <cstring>
#include <initializer_list>
#include <mutex>
#include <string>

#include "nets/folded_encoder.h"

namespace navrl::nets {
namespace {

// cv::setNumThreads is process-wide: an actor is pinned to one core, where extra threads would
// only contend with rendering. Set once, before the first net runs.
void use_one_opencv_thread() {
  static std::once_flag once;
  std::call_once(once, [] { cv::setNumThreads(1); });
}

// A copy of `values` as an fp32 blob of shape `sizes` (row-major, as the weights are stored).
cv::Mat blob(const std::vector<float>& values, std::initializer_list<int> sizes) {
  const std::vector<int> s(sizes);
  cv::Mat m(static_cast<int>(s.size()), s.data(), CV_32F);
  CV_Assert(m.total() == values.size());
  std::memcpy(m.ptr<float>(), values.data(), values.size() * sizeof(float));
  return m;
}

class GraphBuilder {
 public:
  explicit GraphBuilder(cv::dnn::Net& net) : net_(net) {}

  // OpenCV's Convolution takes OIHW weights (blobs[0]) and a bias (blobs[1]), like torch.
  int conv(int input, const FoldedConv& c) {
    cv::dnn::LayerParams p;
    p.set("kernel_size", c.kernel);
    p.set("stride", c.stride);
    p.set("pad", c.padding);
    p.set("num_output", c.out_channels);
    p.set("bias_term", true);
    p.blobs = {blob(c.weight, {c.out_channels, c.in_channels, c.kernel, c.kernel}),
               blob(c.bias, {1, c.out_channels})};
    return add("Convolution", p, {input});
  }

  // Per-channel y = scale * x + shift (axis 1 of NCHW): an unfoldable BatchNorm.
  int affine(int input, const ChannelAffine& a) {
    const int n = static_cast<int>(a.scale.size());
    cv::dnn::LayerParams p;
    p.set("bias_term", true);
    p.set("axis", 1);
    p.blobs = {blob(a.scale, {1, n}), blob(a.shift, {1, n})};
    return add("Scale", p, {input});
  }

  int relu(int input) {
    cv::dnn::LayerParams p;
    return add("ReLU", p, {input});
  }

  int sum(int a, int b) {
    cv::dnn::LayerParams p;
    p.set("operation", "sum");
    return add("Eltwise", p, {a, b});
  }

  // InnerProduct with axis 1 flattens C, H, W in that order, as torch's flatten(1) does, and
  // takes torch's [out][in] weight layout.
  int linear(int input, const FoldedLinear& l) {
    cv::dnn::LayerParams p;
    p.set("num_output", l.out_features);
    p.set("bias_term", true);
    p.set("axis", 1);
    p.blobs = {blob(l.weight, {l.out_features, l.in_features}), blob(l.bias, {1, l.out_features})};
    return add("InnerProduct", p, {input});
  }

  int block(int x, const FoldedResBlock& b) {
    int y = relu(affine(x, b.bn1));
    y = relu(conv(y, b.conv1));
    y = conv(y, b.conv2);
    return sum(y, conv(x, b.shortcut));
  }

  const std::string& last_name() const { return last_name_; }

 private:
  int add(const char* type, cv::dnn::LayerParams& p, std::initializer_list<int> inputs) {
    last_name_ = std::string(type) + std::to_string(count_++);
    p.name = last_name_;
    p.type = type;
    const int id = net_.addLayer(last_name_, type, p);
    int pin = 0;
    for (int in : inputs) net_.connect(in, 0, id, pin++);
    return id;
  }

  cv::dnn::Net& net_;
  int count_ = 0;
  std::string last_name_;
};

class OpenCvEncoder final : public EncoderInference {
 public:
  explicit OpenCvEncoder(const FoldedEncoder& f) : height_(f.height), width_(f.width) {
    GraphBuilder g(net_);
    constexpr int kInput = 0;  // the net's implicit input layer
    int y = g.relu(g.conv(kInput, f.conv1));
    y = g.conv(y, f.conv2);
    for (const FoldedResBlock& b : f.blocks) y = g.block(y, b);
    y = g.relu(g.linear(g.relu(y), f.fc1));
    g.linear(y, f.fc2_mu);
    output_ = g.last_name();
    net_.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
    net_.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  }

  void mu(const float* depth, int batch, float* mu) override {
    if (batch <= 0) return;
    const int sizes[] = {batch, 1, height_, width_};
    // setInput copies into the net's input blob: wrapping the caller's buffer is safe.
    net_.setInput(cv::Mat(4, sizes, CV_32F, const_cast<float*>(depth)));
    const cv::Mat out = net_.forward(output_);
    std::memcpy(mu, out.ptr<float>(), static_cast<std::size_t>(batch) * kLatentDim * sizeof(float));
  }

  const char* name() const override { return "opencv_dnn"; }
  int height() const override { return height_; }
  int width() const override { return width_; }

 private:
  int height_, width_;
  cv::dnn::Net net_;
  std::string output_;
};

}  // namespace

std::unique_ptr<EncoderInference> make_opencv_encoder(const FoldedEncoder& weights) {
  use_one_opencv_thread();
  return std::make_unique<OpenCvEncoder>(weights);
}

}  // namespace navrl::nets
