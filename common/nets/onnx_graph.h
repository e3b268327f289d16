#pragma once
// A minimal ONNX model writer: a graph of nodes over named fp32 tensors, serialised as the
// ONNX ModelProto protobuf (onnx/onnx.proto, IR version 7, default-domain opset 10: the newest
// whose operators OpenCV 4.6's importer reads in the form navrl writes, e.g. Clip's attributes)
// without a protobuf library. Only what navrl's exports need: fp32 initializers, fp32 inputs and
// outputs with a symbolic batch dimension, and int/float/int-list node attributes.
// Torch-free; the field numbers below are onnx.proto's.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace navrl::nets::onnx {

// Node attributes: exactly one member set.
struct Attribute {
  static Attribute integer(std::string name, std::int64_t v);
  static Attribute real(std::string name, float v);
  static Attribute integers(std::string name, std::vector<std::int64_t> v);

  std::string name;
  enum class Kind { kInt, kFloat, kInts } kind = Kind::kInt;
  std::int64_t i = 0;
  float f = 0;
  std::vector<std::int64_t> ints;
};

class Graph {
 public:
  explicit Graph(std::string name) : name_(std::move(name)) {}

  // A graph input or output of fp32 elements; a dimension < 0 is the batch "N".
  void input(const std::string& name, const std::vector<std::int64_t>& dims,
             const std::string& doc = "");
  void output(const std::string& name, const std::vector<std::int64_t>& dims,
              const std::string& doc = "");
  // A constant fp32 tensor; returns its name. values.size() must equal the product of dims.
  std::string constant(const std::string& name, const std::vector<std::int64_t>& dims,
                       const std::vector<float>& values);
  // Appends a node (the graph must stay topologically sorted: inputs exist already).
  void node(const std::string& op_type, const std::vector<std::string>& inputs,
            const std::vector<std::string>& outputs, const std::vector<Attribute>& attributes = {});

  // The whole ModelProto. `metadata` goes to metadata_props (key/value strings).
  std::vector<std::uint8_t> serialize(const std::string& doc,
                                      const std::map<std::string, std::string>& metadata) const;

  std::size_t node_count() const { return nodes_.size(); }

 private:
  struct ValueInfo {
    std::string name, doc;
    std::vector<std::int64_t> dims;
  };
  struct Tensor {
    std::string name;
    std::vector<std::int64_t> dims;
    std::vector<float> values;
  };
  struct Node {
    std::string op_type, name;
    std::vector<std::string> inputs, outputs;
    std::vector<Attribute> attributes;
  };

  std::string name_;
  std::vector<ValueInfo> inputs_, outputs_;
  std::vector<Tensor> initializers_;
  std::vector<Node> nodes_;
};

inline constexpr std::int64_t kIrVersion = 7;
inline constexpr std::int64_t kOpsetVersion = 10;

}  // namespace navrl::nets::onnx
