#include "nets/onnx_graph.h"

#include <cstring>
#include <stdexcept>

namespace navrl::nets::onnx {
namespace {

// Protobuf wire format: a key (field number << 3 | wire type) before every field; repeated
// scalars are written unpacked, which every proto2 and proto3 parser accepts.
class Writer {
 public:
  void varint(std::uint64_t v) {
    while (v >= 0x80) {
      bytes_.push_back(static_cast<std::uint8_t>(v | 0x80));
      v >>= 7;
    }
    bytes_.push_back(static_cast<std::uint8_t>(v));
  }
  void key(int field, int wire_type) {
    varint(static_cast<std::uint64_t>(field) << 3 | static_cast<std::uint64_t>(wire_type));
  }
  void int_field(int field, std::int64_t v) {
    key(field, 0);
    varint(static_cast<std::uint64_t>(v));
  }
  void float_field(int field, float v) {
    key(field, 5);
    std::uint8_t b[4];
    std::memcpy(b, &v, 4);  // little-endian on x86-64, as protobuf wants
    bytes_.insert(bytes_.end(), b, b + 4);
  }
  void bytes_field(int field, const void* data, std::size_t n) {
    key(field, 2);
    varint(n);
    const auto* p = static_cast<const std::uint8_t*>(data);
    bytes_.insert(bytes_.end(), p, p + n);
  }
  void string_field(int field, const std::string& s) {
    if (!s.empty()) bytes_field(field, s.data(), s.size());
  }
  void message_field(int field, const Writer& m) {
    bytes_field(field, m.bytes_.data(), m.bytes_.size());
  }
  const std::vector<std::uint8_t>& bytes() const { return bytes_; }

 private:
  std::vector<std::uint8_t> bytes_;
};

// onnx.proto enums.
constexpr int kFloatType = 1;  // TensorProto.DataType.FLOAT
enum AttributeType { kAttrFloat = 1, kAttrInt = 2, kAttrInts = 7 };

std::int64_t element_count(const std::vector<std::int64_t>& dims) {
  std::int64_t n = 1;
  for (std::int64_t d : dims) n *= d;
  return n;
}

}  // namespace

Attribute Attribute::integer(std::string name, std::int64_t v) {
  Attribute a;
  a.name = std::move(name);
  a.kind = Kind::kInt;
  a.i = v;
  return a;
}

Attribute Attribute::real(std::string name, float v) {
  Attribute a;
  a.name = std::move(name);
  a.kind = Kind::kFloat;
  a.f = v;
  return a;
}

Attribute Attribute::integers(std::string name, std::vector<std::int64_t> v) {
  Attribute a;
  a.name = std::move(name);
  a.kind = Kind::kInts;
  a.ints = std::move(v);
  return a;
}

void Graph::input(const std::string& name, const std::vector<std::int64_t>& dims,
                  const std::string& doc) {
  inputs_.push_back({name, doc, dims});
}

void Graph::output(const std::string& name, const std::vector<std::int64_t>& dims,
                   const std::string& doc) {
  outputs_.push_back({name, doc, dims});
}

std::string Graph::constant(const std::string& name, const std::vector<std::int64_t>& dims,
                            const std::vector<float>& values) {
  if (element_count(dims) != static_cast<std::int64_t>(values.size())) {
    throw std::invalid_argument("ONNX constant '" + name + "': " + std::to_string(values.size()) +
                                " values for a shape of " + std::to_string(element_count(dims)));
  }
  initializers_.push_back({name, dims, values});
  return name;
}

void Graph::node(const std::string& op_type, const std::vector<std::string>& inputs,
                 const std::vector<std::string>& outputs,
                 const std::vector<Attribute>& attributes) {
  nodes_.push_back(
      {op_type, op_type + "_" + std::to_string(nodes_.size()), inputs, outputs, attributes});
}

std::vector<std::uint8_t> Graph::serialize(
    const std::string& doc, const std::map<std::string, std::string>& metadata) const {
  // ValueInfoProto{name 1, type 2 = TypeProto{tensor_type 1 = {elem_type 1, shape 2 =
  // TensorShapeProto{dim 1 = {dim_value 1 | dim_param 2}}}}, doc_string 3}
  const auto value_info = [](const ValueInfo& v) {
    Writer shape;
    for (std::int64_t d : v.dims) {
      Writer dim;
      if (d < 0) {
        dim.string_field(2, "N");
      } else {
        dim.int_field(1, d);
      }
      shape.message_field(1, dim);
    }
    Writer tensor;
    tensor.int_field(1, kFloatType);
    tensor.message_field(2, shape);
    Writer type;
    type.message_field(1, tensor);
    Writer info;
    info.string_field(1, v.name);
    info.message_field(2, type);
    info.string_field(3, v.doc);
    return info;
  };

  Writer graph;
  for (const Node& n : nodes_) {
    // NodeProto{input 1, output 2, name 3, op_type 4, attribute 5}
    Writer node;
    for (const std::string& s : n.inputs) node.bytes_field(1, s.data(), s.size());
    for (const std::string& s : n.outputs) node.bytes_field(2, s.data(), s.size());
    node.string_field(3, n.name);
    node.string_field(4, n.op_type);
    for (const Attribute& a : n.attributes) {
      // AttributeProto{name 1, f 2, i 3, ints 8, type 20}
      Writer attr;
      attr.string_field(1, a.name);
      switch (a.kind) {
        case Attribute::Kind::kInt:
          attr.int_field(3, a.i);
          attr.int_field(20, kAttrInt);
          break;
        case Attribute::Kind::kFloat:
          attr.float_field(2, a.f);
          attr.int_field(20, kAttrFloat);
          break;
        case Attribute::Kind::kInts:
          for (std::int64_t v : a.ints) attr.int_field(8, v);
          attr.int_field(20, kAttrInts);
          break;
      }
      node.message_field(5, attr);
    }
    graph.message_field(1, node);
  }
  graph.string_field(2, name_);
  for (const Tensor& t : initializers_) {
    // TensorProto{dims 1, data_type 2, name 8, raw_data 9 (little-endian fp32)}
    Writer tensor;
    for (std::int64_t d : t.dims) tensor.int_field(1, d);
    tensor.int_field(2, kFloatType);
    tensor.string_field(8, t.name);
    tensor.bytes_field(9, t.values.data(), t.values.size() * sizeof(float));
    graph.message_field(5, tensor);
  }
  for (const ValueInfo& v : inputs_) graph.message_field(11, value_info(v));
  for (const ValueInfo& v : outputs_) graph.message_field(12, value_info(v));

  // ModelProto{ir_version 1, producer_name 2, producer_version 3, doc_string 6, graph 7,
  // opset_import 8 = {domain 1, version 2}, metadata_props 14 = {key 1, value 2}}
  Writer model;
  model.int_field(1, kIrVersion);
  model.string_field(2, "navrl");
  model.string_field(3, "1");
  model.string_field(6, doc);
  model.message_field(7, graph);
  Writer opset;
  opset.int_field(2, kOpsetVersion);  // domain "" = ai.onnx
  model.message_field(8, opset);
  for (const auto& [k, v] : metadata) {
    Writer entry;
    entry.string_field(1, k);
    entry.string_field(2, v);
    model.message_field(14, entry);
  }
  return model.bytes();
}

}  // namespace navrl::nets::onnx
