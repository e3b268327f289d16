#include "nets/onnx_export.h"

#include "nets/onnx_graph.h"

namespace navrl::nets {
namespace {

using onnx::Attribute;
using onnx::Graph;

// Names every intermediate value "<prefix><k>" in creation order.
class Builder {
 public:
  explicit Builder(Graph& g) : g_(g) {}

  std::string fresh(const std::string& prefix) { return prefix + std::to_string(count_++); }

  std::string conv(const std::string& x, const FoldedConv& c, const std::string& name) {
    const std::int64_t k = c.kernel, s = c.stride, p = c.padding;
    const std::string w =
        g_.constant(name + ".weight", {c.out_channels, c.in_channels, k, k}, c.weight);
    const std::string b = g_.constant(name + ".bias", {c.out_channels}, c.bias);
    const std::string y = fresh("conv");
    g_.node("Conv", {x, w, b}, {y},
            {Attribute::integers("kernel_shape", {k, k}), Attribute::integers("strides", {s, s}),
             Attribute::integers("pads", {p, p, p, p}), Attribute::integers("dilations", {1, 1}),
             Attribute::integer("group", 1)});
    return y;
  }

  std::string affine(const std::string& x, const ChannelAffine& a, const std::string& name) {
    const std::int64_t n = static_cast<std::int64_t>(a.scale.size());
    const std::vector<float> zeros(a.scale.size(), 0.0f), ones(a.scale.size(), 1.0f);
    const std::string y = fresh("bn");
    g_.node(
        "BatchNormalization",
        {x, g_.constant(name + ".scale", {n}, a.scale), g_.constant(name + ".shift", {n}, a.shift),
         g_.constant(name + ".mean0", {n}, zeros), g_.constant(name + ".var1", {n}, ones)},
        {y}, {Attribute::real("epsilon", 0.0f)});
    return y;
  }

  // Gemm with transB: torch's [out][in] weight layout, y = x W^T + b.
  std::string linear(const std::string& x, const FoldedLinear& l, const std::string& name,
                     const std::string& out = "") {
    const std::string y = out.empty() ? fresh("fc") : out;
    g_.node("Gemm",
            {x, g_.constant(name + ".weight", {l.out_features, l.in_features}, l.weight),
             g_.constant(name + ".bias", {l.out_features}, l.bias)},
            {y}, {Attribute::integer("transB", 1)});
    return y;
  }

  std::string unary(const std::string& op, const std::string& x,
                    const std::vector<Attribute>& attributes = {}) {
    const std::string y = fresh(op);
    g_.node(op, {x}, {y}, attributes);
    return y;
  }

  std::string binary(const std::string& op, const std::string& a, const std::string& b,
                     const std::string& out = "") {
    const std::string y = out.empty() ? fresh(op) : out;
    g_.node(op, {a, b}, {y});
    return y;
  }

  // Clip with min/max attributes (opset 6-10: OpenCV 4.6 reads no other form).
  std::string clip(const std::string& x, float lo, float hi) {
    const std::string y = fresh("clip");
    g_.node("Clip", {x}, {y}, {Attribute::real("min", lo), Attribute::real("max", hi)});
    return y;
  }

 private:
  Graph& g_;
  int count_ = 0;
};

}  // namespace

std::vector<std::uint8_t> encoder_onnx(const FoldedEncoder& f,
                                       const std::map<std::string, std::string>& metadata) {
  Graph g("navrl_vae_encoder");
  g.input("depth", {-1, 1, f.height, f.width},
          "normalised depth: z along the optical axis / max range, in [0, 1], 1 = no return");
  Builder b(g);
  // encoder_inference.h: conv1 -> ReLU -> conv2 -> 3 ResNet8 blocks -> ReLU -> fc1 -> ReLU
  // -> fc2 (mu rows only).
  std::string y = b.unary("Relu", b.conv("depth", f.conv1, "conv1"));
  y = b.conv(y, f.conv2, "conv2");
  for (std::size_t i = 0; i < f.blocks.size(); ++i) {
    const FoldedResBlock& blk = f.blocks[i];
    const std::string name = "block" + std::to_string(i + 1);
    std::string r = b.unary("Relu", b.affine(y, blk.bn1, name + ".bn1"));
    r = b.unary("Relu", b.conv(r, blk.conv1, name + ".conv1"));
    r = b.conv(r, blk.conv2, name + ".conv2");
    y = b.binary("Add", r, b.conv(y, blk.shortcut, name + ".shortcut"));
  }
  y = b.unary("Flatten", b.unary("Relu", y), {Attribute::integer("axis", 1)});
  y = b.unary("Relu", b.linear(y, f.fc1, "fc1"));
  b.linear(y, f.fc2_mu, "fc2_mu", "mu");
  g.output("mu", {-1, kLatentDim}, "the VAE's latent mean (the policy's latent input)");
  return g.serialize("navrl VAE encoder (thesis appendix B.1), mu only", metadata);
}

std::vector<std::uint8_t> policy_onnx(const PolicyWeights& p,
                                      const std::map<std::string, std::string>& metadata) {
  Graph g("navrl_policy");
  g.input("state", {-1, kStateDim}, "raw state, sim/task.h build_state_observation");
  g.input("latent", {-1, kLatentDim}, "the encoder's mu");
  Builder b(g);
  std::string s = b.clip("state", -p.obs_raw_clip, p.obs_raw_clip);
  s = b.binary("Sub", s, g.constant("obs_mean", {kStateDim}, p.obs_mean));
  s = b.binary("Div", s, g.constant("obs_std", {kStateDim}, p.obs_std));
  s = b.clip(s, -p.obs_clip, p.obs_clip);
  const std::string x = b.fresh("obs");
  g.node("Concat", {s, "latent"}, {x}, {Attribute::integer("axis", 1)});
  std::string h = x;
  const int H = p.rnn_units;
  if (H > 0) {
    // The GRU cell of nets/policy_weights.h, in ops OpenCV dnn 4.6 reads (no ONNX GRU: its
    // importer wants a whole sequence and an initial state per call).
    g.input("hidden", {-1, H}, "the GRU state after the previous step (zeros at episode start)");
    const auto gate = [&](int k) {
      const std::string n = std::to_string(k);
      return std::pair{b.linear(x, p.gru_x[static_cast<std::size_t>(k)], "gru_x" + n),
                       b.linear("hidden", p.gru_h[static_cast<std::size_t>(k)], "gru_h" + n)};
    };
    const auto [xr, hr] = gate(0);
    const auto [xz, hz] = gate(1);
    const auto [xn, hn] = gate(2);
    const std::string r = b.unary("Sigmoid", b.binary("Add", xr, hr));
    const std::string z = b.unary("Sigmoid", b.binary("Add", xz, hz));
    const std::string n = b.unary("Tanh", b.binary("Add", xn, b.binary("Mul", r, hn)));
    b.binary("Add", n, b.binary("Mul", z, b.binary("Sub", "hidden", n)), "hidden_out");
    h = b.fresh("trunk_in");
    g.node("Concat", {x, "hidden_out"}, {h}, {Attribute::integer("axis", 1)});
  }
  for (std::size_t i = 0; i < p.trunk.size(); ++i) {
    h = b.unary("Elu", b.linear(h, p.trunk[i], "trunk" + std::to_string(i)),
                {Attribute::real("alpha", 1.0f)});
  }
  b.linear(h, p.mu_head, "mu_head", "action_mean");
  std::string v = b.linear(h, p.value_head, "value_head");
  v = b.clip(v, -PolicyWeights::kValueClip, PolicyWeights::kValueClip);
  v = b.binary("Mul", v, g.constant("value_std", {1}, {p.value_std}));
  b.binary("Add", v, g.constant("value_mean", {1}, {p.value_mean}), "value");
  g.output("action_mean", {-1, kActionDim},
           "policy mean in [-1, 1] after clipping: forward velocity, vertical velocity, yaw rate");
  g.output("value", {-1, 1}, "the critic's estimate of the return");
  if (H > 0)
    g.output("hidden_out", {-1, H}, "the GRU state after this step: the next one's hidden");
  return g.serialize("navrl actor-critic (thesis §5.1.3) with its observation normalisers",
                     metadata);
}

}  // namespace navrl::nets
