#include "actors/export_command.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <opencv2/dnn.hpp>
#include <random>
#include <sstream>

#include "actors/env.h"
#include "actors/evaluator.h"
#include "cli/app.h"
#include "nets/encoder_inference.h"
#include "nets/net_blob.h"
#include "nets/onnx_export.h"
#include "nets/policy_file.h"
#include "nets/policy_inference.h"
#include "nets/policy_weights.h"
#include "sim/observation_layout.h"
#include "util/npz.h"
#include "util/sections.h"

namespace navrl::actors {
namespace {

namespace fs = std::filesystem;

struct ExportOptions {
  std::string checkpoint;
  std::string output;
  int samples = 64;
  int level = 5;
  std::uint64_t seed = 7000001;
  double tolerance = 1e-4;
};

}  // namespace

ExportSamples record_export_samples(const EvalPolicy& p, int count, int level, std::uint64_t seed) {
  const int h = p.config.sim.camera_height, w = p.config.sim.camera_width;
  SimConfig sim = p.config.sim;
  sim.level = level;
  sim.layout.clear();
  sim.state_action_noise_std = 0;
  sim.depth_noise = "none";
  sim.depth_noise_std = 0;
  sim.depth_latency_steps = 0;
  EnvParams params = make_env_params(sim);
  static const sim::EmbreeDevice device;
  Env env(params, device);
  const std::unique_ptr<nets::EncoderInference> encoder = nets::make_torch_encoder(p.encoder, h, w);
  nets::PolicyInference policy(p.policy);

  ExportSamples s;
  s.height = h;
  s.width = w;
  s.level = level;
  s.seed = seed;
  s.log_std.assign(policy.log_std().begin(), policy.log_std().end());
  s.rnn_units = policy.rnn_units();
  const std::size_t H = static_cast<std::size_t>(s.rnn_units);
  std::vector<float> hidden(H, 0.f), hidden_in(H);
  // Every 3rd step of the policy's own flights (the deterministic mean with a little
  // exploration noise so that samples are not one trajectory's), episodes from seed, seed+1...
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> noise(0.0f, 0.3f);
  std::vector<float> mu(kLatentDim), obs(kObsDim), mean(kActionDim), action(kActionDim);
  float value = 0;
  std::uint64_t episode = seed;
  env.reset(episode);
  for (int step = 0; static_cast<int>(s.value.size()) < count; ++step) {
    const std::vector<float>& depth = env.depth();
    encoder->mu(depth.data(), 1, mu.data());
    assemble_observations(env.state_obs().data(), mu.data(), 1, obs.data());
    hidden_in = hidden;
    policy.act(obs.data(), 1, mean.data(), &value, H > 0 ? hidden.data() : nullptr);
    if (step % 3 == 0) {
      s.hidden.insert(s.hidden.end(), hidden_in.begin(), hidden_in.end());
      s.hidden_out.insert(s.hidden_out.end(), hidden.begin(), hidden.end());
      s.depth.insert(s.depth.end(), depth.begin(), depth.end());
      s.state.insert(s.state.end(), env.state_obs().begin(), env.state_obs().end());
      s.mu.insert(s.mu.end(), mu.begin(), mu.end());
      s.action_mean.insert(s.action_mean.end(), mean.begin(), mean.end());
      s.value.push_back(value);
    }
    for (int a = 0; a < kActionDim; ++a)
      action[static_cast<std::size_t>(a)] = mean[static_cast<std::size_t>(a)] + noise(rng);
    if (env.step(action.data()).end.outcome != sim::Outcome::kNone) {
      env.reset(++episode);
      std::fill(hidden.begin(), hidden.end(), 0.f);  // a new episode starts from zeros
    }
  }
  return s;
}

ExportCheck check_onnx_with_opencv(const std::string& encoder_onnx, const std::string& policy_onnx,
                                   const ExportSamples& s) {
  const int n = static_cast<int>(s.value.size());
  cv::dnn::Net enc = cv::dnn::readNetFromONNX(encoder_onnx);
  cv::dnn::Net pol = cv::dnn::readNetFromONNX(policy_onnx);
  for (cv::dnn::Net* net : {&enc, &pol}) {
    net->setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
    net->setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  }
  const int depth_sizes[] = {n, 1, s.height, s.width};
  enc.setInput(cv::Mat(4, depth_sizes, CV_32F, const_cast<float*>(s.depth.data())), "depth");
  const cv::Mat mu = enc.forward("mu").clone();
  const int state_sizes[] = {n, kStateDim}, latent_sizes[] = {n, kLatentDim};
  pol.setInput(cv::Mat(2, state_sizes, CV_32F, const_cast<float*>(s.state.data())), "state");
  // The policy is checked on navrl's own latents, so its error is its own.
  pol.setInput(cv::Mat(2, latent_sizes, CV_32F, const_cast<float*>(s.mu.data())), "latent");
  std::vector<cv::String> names{"action_mean", "value"};
  if (s.rnn_units > 0) {
    const int hidden_sizes[] = {n, s.rnn_units};
    pol.setInput(cv::Mat(2, hidden_sizes, CV_32F, const_cast<float*>(s.hidden.data())), "hidden");
    names.push_back("hidden_out");
  }
  std::vector<cv::Mat> outs;
  pol.forward(outs, names);

  // max |got - want| / max(1, |want|): absolute for outputs of order 1 (mu, actions),
  // relative for the value, whose scale is the return's (hundreds).
  const auto max_diff = [](const cv::Mat& got, const std::vector<float>& want) {
    if (got.total() != want.size()) {
      throw std::runtime_error("OpenCV dnn output has " + std::to_string(got.total()) +
                               " values, navrl's has " + std::to_string(want.size()));
    }
    double d = 0;
    const float* g = got.ptr<float>();
    for (std::size_t i = 0; i < want.size(); ++i) {
      d = std::max(d, std::abs(double(g[i]) - want[i]) / std::max(1.0, std::abs(double(want[i]))));
    }
    return d;
  };
  ExportCheck c;
  c.samples = n;
  c.mu_max_abs = max_diff(mu, s.mu);
  c.action_max_abs = max_diff(outs[0], s.action_mean);
  c.value_max_rel = max_diff(outs[1], s.value);
  if (s.rnn_units > 0) c.hidden_max_abs = max_diff(outs[2], s.hidden_out);
  return c;
}

namespace {

std::string yaml_list(const std::vector<float>& v) {
  std::ostringstream o;
  o << std::setprecision(9) << "[";
  for (std::size_t i = 0; i < v.size(); ++i) o << (i ? ", " : "") << v[i];
  o << "]";
  return o.str();
}

// model.yaml: everything a deployment must reproduce around the two ONNX files.
std::string model_yaml(const EvalPolicy& p, const nets::PolicyWeights& w, const ExportCheck& c,
                       const std::string& counters) {
  const SimConfig& sim = p.config.sim;
  std::ostringstream y;
  y << std::setprecision(9);
  y << "# navrl export: a trained policy for use outside navrl (README, \"Using a trained policy\n"
       "# elsewhere\"). Frames: W world (z up), B body (x forward, z up), C camera, G goal\n"
       "# (parallel to W, at the goal). Each control step (every "
    << sim.physics_dt_s * sim.substeps
    << " s):\n"
       "#   depth image -> preprocess (camera:) -> encoder.onnx -> mu [64]\n"
       "#   state (observation.state:) and mu -> policy.onnx -> action_mean [3]\n"
       "#   clip to [-1, 1] and scale (action:) -> velocity command for the flight controller\n"
    << "format: navrl-export/1\n"
    << "source:\n"
    << "  checkpoint: \"" << p.path << "\"\n"
    << "  policy_architecture: \"" << nets::policy_architecture(w.rnn_units) << "\"\n"
    << "  encoder_architecture: \""
    << nets::encoder_architecture(sim.camera_height, sim.camera_width) << "\"\n";
  if (!counters.empty()) y << "  counters: {" << counters << "}\n";
  y << "control_period_s: " << sim.physics_dt_s * sim.substeps << "\n"
    << "camera:\n"
    << "  width_px: " << sim.camera_width << "\n"
    << "  height_px: " << sim.camera_height << "\n"
    << "  hfov_rad: " << sim.camera_hfov_rad << "   # pinhole, square pixels, principal point "
    << "at the image centre\n"
    << "  focal_px: " << (sim.camera_width / 2.0) / std::tan(sim.camera_hfov_rad / 2.0) << "\n"
    << "  min_range_m: " << sim.camera_min_range_m << "\n"
    << "  max_range_m: " << sim.camera_max_range_m << "\n"
    << "  p_BC_m: [" << sim.camera_x_m << ", 0, " << sim.camera_z_m << "]   # camera in B\n"
    << "  pitch_rad: " << sim.camera_pitch_rad << "   # positive looks down\n"
    << "  preprocess: >-\n"
       "    depth [m] is the z-depth along the optical axis (not the ray length), row 0 at the\n"
       "    top. value = depth / max_range_m clipped to [0, 1]; no return, invalid (0 or NaN\n"
       "    from a stereo sensor) or beyond max range = 1.0; nearer than min_range_m = 0.0.\n"
       "    Shape [N, 1, height_px, width_px], float32.\n"
    << "observation:\n"
    << "  state:   # [13] float32, goal frame G (thesis eq. 4.2/4.3)\n"
    << "    - {index: 0-2, name: p_GB_B, unit: m, note: \"body position relative to the goal,"
       " in B, divided by position_scale\"}\n"
    << "    - {index: 3-5, name: v_GB_B, unit: m/s, note: \"linear velocity in B\"}\n"
    << "    - {index: 6-9, name: q_GB, unit: \"1\", note: \"orientation w, x, y, z with w >= 0"
       " (G is parallel to W)\"}\n"
    << "    - {index: 10-12, name: w_GB_B, unit: rad/s, note: \"angular velocity in B\"}\n"
    << "  position_scale: "
    << (sim.normalize_position ? "\"X / 16 (X = length of the flight area"
                                 " along the start-goal line [m])\""
                               : "1")
    << "\n"
    << "  latent: \"[64] float32, encoder.onnx's mu\"\n"
    << "  normalisation_in_policy_onnx:   # folded in; listed for reference only\n"
    << "    raw_clip: " << w.obs_raw_clip << "\n"
    << "    state_mean: " << yaml_list(w.obs_mean) << "\n"
    << "    state_std: " << yaml_list(w.obs_std) << "\n"
    << "    clip: " << w.obs_clip << "\n"
    << "action:   # action_mean, clipped to [-1, 1], times these limits\n"
    << "  - {index: 0, name: u, unit: m/s, max: " << sim.u_max_mps
    << ", note: \"desired body-x (forward) velocity\"}\n"
    << "  - {index: 1, name: w, unit: m/s, max: " << sim.w_max_mps
    << ", note: \"desired body-z (vertical) velocity\"}\n"
    << "  - {index: 2, name: r, unit: rad/s, max: " << sim.r_max_radps
    << ", note: \"desired yaw rate\"}\n"
    << "recurrent_state:   # GRU policies: policy.onnx's hidden -> hidden_out\n"
    << "  units: " << w.rnn_units << "   # 0: none (the MLP policy)\n"
    << "  note: \"feed each step's hidden_out back as the next step's hidden; zeros when an "
       "episode (flight) starts\"\n"
    << "symmetric: " << (p.config.policy.symmetric ? "true" : "false")
    << "   # policy.symmetric: command = (a + S a_m) / 2, mirror: below\n"
    << "mirror:   # the y -> -y mirror image of a step, for a symmetric policy's second stream\n"
    << "  depth: flip_left_right   # the preprocessed image's columns reversed\n"
    << "  state_sign: " << yaml_list({kStateMirrorSign.begin(), kStateMirrorSign.end()})
    << "   # a_m = action_mean of (state * state_sign, mu of the flipped image)\n"
    << "  action_sign: " << yaml_list({kActionMirrorSign.begin(), kActionMirrorSign.end()})
    << "   # S\n"
    << "  note: \"the mirror stream keeps its own recurrent state; samples.npz holds the "
       "network itself (one stream)\"\n"
    << "action_log_std: " << yaml_list({w.log_std.begin(), w.log_std.end()})
    << "   # the training policy's exploration noise; deployments act on the mean\n"
    << "verification:   # OpenCV dnn on samples.npz against navrl's libtorch outputs\n"
    << "  samples: " << c.samples << "\n"
    << "  mu_max_abs_diff: " << c.mu_max_abs << "\n"
    << "  action_mean_max_abs_diff: " << c.action_max_abs << "\n"
    << "  value_max_rel_diff: " << c.value_max_rel << "\n"
    << "  hidden_out_max_abs_diff: " << c.hidden_max_abs << "\n";
  return y.str();
}

std::string counters_text(const std::string& checkpoint) {
  try {
    const nets::PolicyFile f = nets::read_policy_file(checkpoint);
    std::ostringstream o;
    o << std::setprecision(12);
    bool first = true;
    for (const auto& [k, v] : f.counters) {
      o << (first ? "" : ", ") << k << ": " << v;
      first = false;
    }
    return o.str();
  } catch (const std::exception&) {
    return "";
  }
}

int run_export(const ExportOptions& o) {
  const EvalPolicy p = load_eval_policy(o.checkpoint);
  const int h = p.config.sim.camera_height, w = p.config.sim.camera_width;
  fs::create_directories(o.output);
  const std::map<std::string, std::string> meta = {
      {"source_checkpoint", o.checkpoint}, {"camera", std::to_string(w) + "x" + std::to_string(h)}};
  const nets::PolicyWeights weights = nets::read_policy_weights(p.policy);
  const std::string enc_path = (fs::path(o.output) / "encoder.onnx").string();
  const std::string pol_path = (fs::path(o.output) / "policy.onnx").string();
  write_file_atomic(enc_path, nets::encoder_onnx(nets::fold_encoder(p.encoder, h, w), meta));
  write_file_atomic(pol_path, nets::policy_onnx(weights, meta));

  std::cout << "export: flying the policy on level " << o.level << " worlds for " << o.samples
            << " samples\n";
  const ExportSamples s = record_export_samples(p, o.samples, o.level, o.seed);
  const auto n = static_cast<std::int64_t>(s.value.size());
  const std::string npz_path = (fs::path(o.output) / "samples.npz").string();
  std::vector<util::NpyArray> arrays = {{"depth", {n, 1, h, w}, s.depth},
                                        {"state", {n, kStateDim}, s.state},
                                        {"latent", {n, kLatentDim}, s.mu},
                                        {"mu", {n, kLatentDim}, s.mu},
                                        {"action_mean", {n, kActionDim}, s.action_mean},
                                        {"value", {n, 1}, s.value},
                                        {"log_std", {kActionDim}, s.log_std}};
  if (s.rnn_units > 0) {
    arrays.push_back({"hidden", {n, s.rnn_units}, s.hidden});
    arrays.push_back({"hidden_out", {n, s.rnn_units}, s.hidden_out});
  }
  util::write_npz(npz_path, arrays);

  const ExportCheck c = check_onnx_with_opencv(enc_path, pol_path, s);
  const std::string yaml_path = (fs::path(o.output) / "model.yaml").string();
  write_file_atomic(yaml_path, to_bytes(model_yaml(p, weights, c, counters_text(o.checkpoint))));

  std::cout << std::scientific << std::setprecision(2) << "export: OpenCV dnn vs navrl on "
            << c.samples << " samples: max |d mu| " << c.mu_max_abs << ", max |d action_mean| "
            << c.action_max_abs << ", max |d value|/max(1,|value|) " << c.value_max_rel;
  if (s.rnn_units > 0) std::cout << ", max |d hidden_out| " << c.hidden_max_abs;
  std::cout << " (tolerance " << o.tolerance << ")\n"
            << "export: wrote " << enc_path << ", " << pol_path << ", " << yaml_path << ", "
            << npz_path << "\n";
  if (c.mu_max_abs > o.tolerance || c.action_max_abs > o.tolerance ||
      c.value_max_rel > o.tolerance || c.hidden_max_abs > o.tolerance) {
    std::cerr << "export: the ONNX files do not reproduce navrl within " << o.tolerance << "\n";
    return 1;
  }
  return 0;
}

}  // namespace

void register_export_command(cli::CommandRegistry& registry) {
  auto o = std::make_shared<ExportOptions>();
  CLI::App& cmd = registry.add(
      nullptr, "export",
      "write a trained policy as encoder.onnx + policy.onnx, model.yaml (camera, observation "
      "layout, action scaling) and samples.npz (inputs with navrl's outputs), checked with "
      "OpenCV dnn",
      [o](const Config&) { return run_export(*o); });
  cmd.add_option("--checkpoint", o->checkpoint,
                 "a learner checkpoint or policy file (e.g. deploy/models/policy_128x72.ckpt)")
      ->required();
  cmd.add_option("--output,-o", o->output, "directory to write")->required();
  cmd.add_option("--samples", o->samples, "samples in samples.npz")->check(CLI::Range(1, 4096));
  cmd.add_option("--level", o->level, "curriculum level of the sample flights")
      ->check(CLI::Range(0, 7));
  cmd.add_option("--seed", o->seed, "first episode seed of the sample flights");
  cmd.add_option("--tolerance", o->tolerance, "largest |OpenCV dnn - navrl| accepted on any output")
      ->check(CLI::Range(0.0, 1.0));
}

}  // namespace navrl::actors
