#include "actors/export_command.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "nets/folded_encoder.h"
#include "nets/net_blob.h"
#include "nets/onnx_export.h"
#include "nets/policy.h"
#include "nets/policy_weights.h"
#include "util/sections.h"

namespace navrl::actors {
namespace {

namespace fs = std::filesystem;

const std::string kPolicy = std::string(NAVRL_SOURCE_DIR) + "/deploy/models/policy_128x72.ckpt";

struct Exported {
  std::string encoder, policy;
};

Exported write_onnx(const EvalPolicy& p, const nets::PolicyWeights& w, const std::string& tag) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("export_" + tag);
  fs::create_directories(dir);
  const int h = p.config.sim.camera_height, wd = p.config.sim.camera_width;
  Exported e{(dir / "encoder.onnx").string(), (dir / "policy.onnx").string()};
  write_file_atomic(e.encoder, nets::encoder_onnx(nets::fold_encoder(p.encoder, h, wd)));
  write_file_atomic(e.policy, nets::policy_onnx(w));
  return e;
}

// The committed reference policy, exported and run by OpenCV dnn on rendered level-5 depth
// images and the policy's own states: equal to navrl's libtorch outputs within 1e-4 (fp32
// reorderings of a 0.1 GFLOP encoder are ~1e-6).
TEST(Export, OnnxFilesReproduceNavrlUnderOpenCvDnn) {
  const EvalPolicy p = load_eval_policy(kPolicy);
  const ExportSamples s = record_export_samples(p, 24, 5, 7000001);
  ASSERT_EQ(s.value.size(), 24u);
  const Exported e = write_onnx(p, nets::read_policy_weights(p.policy), "ok");
  const ExportCheck c = check_onnx_with_opencv(e.encoder, e.policy, s);
  EXPECT_EQ(c.samples, 24);
  EXPECT_LT(c.mu_max_abs, 1e-4);
  EXPECT_LT(c.action_max_abs, 1e-4);
  EXPECT_LT(c.value_max_rel, 1e-4);
}

// The check is not blind: a policy file whose exported normaliser differs from navrl's by a
// hundredth of a standard deviation on one state feature is caught.
TEST(Export, CheckDetectsAPerturbedNormaliser) {
  const EvalPolicy p = load_eval_policy(kPolicy);
  const ExportSamples s = record_export_samples(p, 8, 5, 7000001);
  nets::PolicyWeights w = nets::read_policy_weights(p.policy);
  w.obs_mean[0] += 0.01f * w.obs_std[0];
  const Exported e = write_onnx(p, w, "perturbed");
  const ExportCheck c = check_onnx_with_opencv(e.encoder, e.policy, s);
  EXPECT_LT(c.mu_max_abs, 1e-4);      // the encoder is untouched
  EXPECT_GT(c.action_max_abs, 1e-4);  // the policy is not
}

// A GRU policy (seeded, untrained: the check is about the graph, not the flying) on the
// reference's encoder: policy.onnx's hidden -> hidden_out reproduces navrl's GRU step, and
// one perturbed recurrent weight is caught.
TEST(Export, GruPolicyOnnxCarriesTheStateLikeNavrl) {
  EvalPolicy p = load_eval_policy(kPolicy);
  torch::manual_seed(9);
  nets::PolicyNet net(0.0, 16);
  p.policy = nets::save_module(*net, net->architecture());
  const ExportSamples s = record_export_samples(p, 24, 5, 7000001);
  ASSERT_EQ(s.rnn_units, 16);
  ASSERT_EQ(s.hidden.size(), 24u * 16);
  ASSERT_EQ(s.hidden_out.size(), 24u * 16);
  double largest = 0;
  for (float h : s.hidden) largest = std::max(largest, double(std::abs(h)));
  EXPECT_GT(largest, 0.05);  // the samples start from carried, non-zero states
  const nets::PolicyWeights w = nets::read_policy_weights(p.policy);
  EXPECT_EQ(w.rnn_units, 16);
  EXPECT_EQ(w.trunk[0].in_features, kObsDim + 16);
  const Exported e = write_onnx(p, w, "gru");
  const ExportCheck c = check_onnx_with_opencv(e.encoder, e.policy, s);
  EXPECT_LT(c.action_max_abs, 1e-4);
  EXPECT_LT(c.value_max_rel, 1e-4);
  EXPECT_LT(c.hidden_max_abs, 1e-4);
  nets::PolicyWeights bad = w;
  bad.gru_h[2].weight[3] += 0.05f;
  const ExportCheck d = check_onnx_with_opencv(e.encoder, write_onnx(p, bad, "gru_bad").policy, s);
  EXPECT_GT(d.hidden_max_abs, 1e-4);
}

TEST(Export, PolicyWeightsCarryTheNormaliserAndLayerSizes) {
  const EvalPolicy p = load_eval_policy(kPolicy);
  const nets::PolicyWeights w = nets::read_policy_weights(p.policy);
  EXPECT_EQ(w.trunk[0].in_features, kObsDim);
  EXPECT_EQ(w.trunk[0].out_features, 256);
  EXPECT_EQ(w.trunk[2].out_features, 64);
  EXPECT_EQ(w.mu_head.out_features, kActionDim);
  EXPECT_EQ(w.obs_mean.size(), static_cast<std::size_t>(kStateDim));
  EXPECT_GT(w.obs_raw_clip, 0.0f);
  EXPECT_GT(w.value_std, 0.0f);
}

}  // namespace
}  // namespace navrl::actors
