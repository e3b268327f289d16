#pragma once
// `navrl export`: a trained policy as ONNX files with the facts a deployment must reproduce
// (nets/onnx_export.h for the graphs), plus samples of real inputs with navrl's outputs.
//   DIR/encoder.onnx   normalised depth [N,1,H,W] -> mu [N,64]
//   DIR/policy.onnx    state [N,13], latent [N,64] -> action_mean [N,3], value [N,1]; a GRU
//                      policy also hidden [N,H] -> hidden_out [N,H] (nets/onnx_export.h)
//   DIR/model.yaml     camera model and depth preprocessing, observation layout, action
//                      scaling and units, source, verification
//   DIR/samples.npz    float32: depth [N,1,H,W], state [N,13], mu and latent [N,64] (libtorch
//                      encoder), action_mean [N,3], value [N,1] (navrl's policy), log_std [3];
//                      GRU policies also hidden and hidden_out [N,H]
// The export runs both ONNX files with OpenCV dnn on the samples and fails if any output is
// further than --tolerance from navrl's (relative for the value: its scale is the return's).

#include <cstdint>
#include <string>
#include <vector>

#include "actors/evaluator.h"

namespace navrl::cli {
class CommandRegistry;
}

namespace navrl::actors {

struct ExportSamples {
  int height = 0, width = 0, level = 0;
  std::uint64_t seed = 0;
  std::vector<float> depth;        // [n][height][width]
  std::vector<float> state;        // [n][13]
  std::vector<float> mu;           // [n][64] libtorch encoder (the reference)
  std::vector<float> action_mean;  // [n][3]  PolicyInference
  std::vector<float> value;        // [n]
  std::vector<float> log_std;      // [3]
  int rnn_units = 0;               // H of a GRU policy (0: MLP)
  std::vector<float> hidden;       // [n][H] the state each sample's step started from
  std::vector<float> hidden_out;   // [n][H] the state after it
};

// `count` observations from the policy's own flights on random worlds of `level` (episode
// seeds from `seed`), with navrl's encoder and policy outputs for each.
ExportSamples record_export_samples(const EvalPolicy& p, int count, int level, std::uint64_t seed);

struct ExportCheck {
  int samples = 0;
  double mu_max_abs = 0, action_max_abs = 0;  // max |OpenCV - navrl|
  double value_max_rel = 0;                   // max |OpenCV - navrl| / max(1, |navrl|)
  double hidden_max_abs = 0;                  // GRU policies: the state after the step
};

// Runs the two ONNX files with OpenCV dnn on `s` and compares with navrl's outputs.
ExportCheck check_onnx_with_opencv(const std::string& encoder_onnx, const std::string& policy_onnx,
                                   const ExportSamples& s);

void register_export_command(cli::CommandRegistry& registry);

}  // namespace navrl::actors
