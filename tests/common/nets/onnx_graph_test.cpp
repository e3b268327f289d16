#include "nets/onnx_graph.h"

#include <gtest/gtest.h>

#include <opencv2/dnn.hpp>

namespace navrl::nets::onnx {
namespace {

// y = Relu(x W^T + b) on a hand-sized graph: the writer's protobuf read back by OpenCV's ONNX
// importer, independent of navrl's networks.
TEST(OnnxGraph, GemmReluGraphRunsInOpenCvWithHandComputedOutput) {
  Graph g("tiny");
  g.input("x", {-1, 2});
  g.node("Gemm", {"x", g.constant("W", {2, 2}, {1, 2, 3, 4}), g.constant("b", {2}, {0.5f, -10.0f})},
         {"h"}, {Attribute::integer("transB", 1)});
  g.node("Relu", {"h"}, {"y"});
  g.output("y", {-1, 2});
  const std::vector<std::uint8_t> bytes = g.serialize("test", {{"k", "v"}});
  cv::dnn::Net net =
      cv::dnn::readNetFromONNX(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  const float x[] = {1, 1, 2, 3};  // two rows
  const int sizes[] = {2, 2};
  net.setInput(cv::Mat(2, sizes, CV_32F, const_cast<float*>(x)));
  const cv::Mat y = net.forward("y");
  // row 1: (1*1 + 1*2 + 0.5, 1*3 + 1*4 - 10) = (3.5, -3 -> 0)
  // row 2: (2 + 6 + 0.5, 6 + 12 - 10) = (8.5, 8)
  ASSERT_EQ(y.total(), 4u);
  EXPECT_FLOAT_EQ(y.ptr<float>()[0], 3.5f);
  EXPECT_FLOAT_EQ(y.ptr<float>()[1], 0.0f);
  EXPECT_FLOAT_EQ(y.ptr<float>()[2], 8.5f);
  EXPECT_FLOAT_EQ(y.ptr<float>()[3], 8.0f);
}

TEST(OnnxGraph, ConstantOfTheWrongSizeIsRefused) {
  Graph g("bad");
  EXPECT_THROW(g.constant("W", {2, 3}, {1, 2, 3}), std::invalid_argument);
}

}  // namespace
}  // namespace navrl::nets::onnx
