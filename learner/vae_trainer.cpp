#include "learner/vae_trainer.h"

#include <torch/torch.h>

#include <cstring>
#include <thread>

#include "config/depth_sensor_config.h"
#include "nets/depth_filter.h"
#include "nets/encoder_inference.h"
#include "nets/net_blob.h"
#include "nets/vae.h"
#include "nets/vae_inference.h"
#include "nets/vae_loss.h"
#include "sim/observation_layout.h"
#include "util/heap.h"

namespace navrl::learner {

struct VaeTrainer::Impl {
  Impl(int h, int w, const VaeConfig& c)
      : vae(h, w),
        adam(vae->parameters(), c.lr),
        bf16(nets::precision_setting("vae.precision", c.precision) ==
             nets::EncoderPrecision::kBf16) {
    loss.reconstruction = c.reconstruction;
    loss.depth_weighted = c.depth_weighted;
    loss.edge = c.edge;
    loss.alpha_depth = c.alpha_depth;
    loss.k_edge = c.k_edge;
    loss.kl_weight = c.kl_weight;
  }
  nets::Vae vae;
  torch::optim::Adam adam;
  nets::VaeEncoder anchor{nullptr};  // frozen copy for fine-tuning
  nets::VaeLossParams loss;
  bool bf16;  // vae.precision: training steps in bf16 mixed precision
  nets::IpBasicParams filter;
  std::int64_t steps = 0;
  std::vector<float> targets, masks;  // scratch, reused between batches
  // Denoising: the noise model, its generator and the noisy copy of the current batch.
  bool noisy_inputs = false;
  sim::DepthSensorParams noise;
  sim::CameraModel camera;
  std::mt19937_64 noise_rng;
  std::vector<float> noisy;
  std::vector<std::uint8_t> noise_scratch;

  // The network's input for a batch: the images, or their noisy copies when denoising.
  const float* inputs(const float* depth, int n, int h, int w) {
    if (!noisy_inputs) return depth;
    const std::size_t px = static_cast<std::size_t>(h) * w;
    noisy.assign(depth, depth + n * px);
    for (int i = 0; i < n; ++i) {
      sim::apply_depth_noise(noise, camera, noise_rng, noisy.data() + i * px, noise_scratch);
    }
    return noisy.data();
  }

  // Builds the IP-Basic targets (and edge masks) of a batch into the scratch buffers.
  void prepare(const float* depth, int n, int h, int w, bool need_masks) {
    const std::size_t px = static_cast<std::size_t>(h) * w;
    targets.resize(n * px);
    masks.resize(need_masks ? n * px : 0);
    // One image per task on libtorch's threads (each image's filter is independent).
    at::parallel_for(0, n, 1, [&](std::int64_t i0, std::int64_t i1) {
      for (std::int64_t i = i0; i < i1; ++i) {
        nets::ip_basic(depth + i * px, w, h, targets.data() + i * px, filter);
        if (need_masks) nets::edge_mask(targets.data() + i * px, w, h, masks.data() + i * px);
      }
    });
  }

  // Targets for the batch (from the clean images), the forward pass on the inputs (z sampled
  // or mu; in bf16 mixed precision if `mixed`) and the configured loss in fp32; `x` is the
  // input tensor the loss saw.
  nets::VaeLossTerms loss_of(const float* depth, int n, int h, int w, bool sample, bool mixed,
                             torch::Tensor* x_out = nullptr) {
    prepare(depth, n, h, w, loss.edge);
    const auto opts = torch::TensorOptions().dtype(torch::kFloat32);
    const torch::Tensor x =
        torch::from_blob(const_cast<float*>(inputs(depth, n, h, w)), {n, 1, h, w}, opts);
    if (x_out) *x_out = x;
    const torch::Tensor target = torch::from_blob(targets.data(), {n, 1, h, w}, opts);
    const torch::Tensor mask =
        loss.edge ? torch::from_blob(masks.data(), {n, 1, h, w}, opts) : torch::Tensor();
    nets::VaeOutput out;
    {
      nets::CpuBf16Autocast autocast(mixed);
      out = vae->forward(x, sample);
    }
    return nets::vae_loss(out.reconstruction.to(torch::kFloat32), target, mask,
                          out.mu.to(torch::kFloat32), out.log_var.to(torch::kFloat32), loss);
  }
};

namespace {

VaeLossValues values(const nets::VaeLossTerms& t, int n) {
  VaeLossValues v;
  v.total = t.total.item<double>();
  v.reconstruction = t.reconstruction.item<double>();
  v.edge = t.edge.item<double>();
  v.kl = t.kl.item<double>();
  v.images = n;
  return v;
}

}  // namespace

VaeTrainer::VaeTrainer(int height, int width, const VaeConfig& config, std::uint64_t seed,
                       double max_range_m)
    : height_(height), width_(width) {
  torch::manual_seed(seed);       // seeded initialisation (and the reparametrisation noise)
  keep_freed_memory_for_reuse();  // a step's activations are reused, not faulted in again
  impl_ = std::make_unique<Impl>(height, width, config);
  impl_->filter.max_range_m = max_range_m;
}

VaeTrainer::~VaeTrainer() = default;

void VaeTrainer::set_input_noise(const sim::DepthSensorParams& noise,
                                 const sim::CameraModel& camera, std::uint64_t seed) {
  if (camera.width != width_ || camera.height != height_) {
    throw std::invalid_argument("VaeTrainer::set_input_noise: camera " +
                                std::to_string(camera.width) + "x" + std::to_string(camera.height) +
                                " does not match the VAE's " + std::to_string(width_) + "x" +
                                std::to_string(height_));
  }
  Impl& m = *impl_;
  m.noisy_inputs = noise.model != sim::DepthNoiseModel::kNone;
  m.noise = noise;
  m.camera = camera;
  m.noise_rng.seed(seed);
}

VaeLossValues VaeTrainer::train_step(const float* depth, int n) {
  Impl& m = *impl_;
  m.vae->train();
  const nets::VaeLossTerms t = m.loss_of(depth, n, height_, width_, /*sample=*/true, m.bf16);
  m.adam.zero_grad();
  t.total.backward();
  m.adam.step();
  ++m.steps;
  return values(t, n);
}

void VaeTrainer::set_anchor() {
  Impl& m = *impl_;
  // A copy through the blob format (the modules are not Cloneable): parameters and buffers.
  m.anchor = nets::VaeEncoder(height_, width_);
  nets::load_module(*m.anchor, m.anchor->architecture(), encoder_blob());
  m.anchor->eval();
  for (auto& p : m.anchor->parameters()) p.set_requires_grad(false);
}

VaeLossValues VaeTrainer::finetune_step(const float* depth, int n, double anchor_weight) {
  Impl& m = *impl_;
  if (!m.anchor) set_anchor();
  m.vae->train();
  torch::Tensor x;  // what the encoder saw (noisy when denoising), anchored below
  nets::VaeLossTerms t = m.loss_of(depth, n, height_, width_, /*sample=*/true, m.bf16, &x);
  torch::Tensor anchor_term;
  {
    nets::CpuBf16Autocast autocast(m.bf16);
    torch::Tensor mu_old;
    {
      torch::NoGradGuard no_grad;
      mu_old = m.anchor->forward(x).narrow(1, 0, kLatentDim).to(torch::kFloat32);
    }
    // The encoder runs again in eval mode so BatchNorm uses the running statistics the
    // actors use: the anchor constrains the mu the policy actually sees.
    m.vae->encoder->eval();
    const torch::Tensor mu_new =
        m.vae->encoder->forward(x).narrow(1, 0, kLatentDim).to(torch::kFloat32);
    m.vae->encoder->train();
    anchor_term = (mu_new - mu_old).pow(2).sum(1).mean();
  }
  const torch::Tensor total = t.total + anchor_weight * anchor_term;
  m.adam.zero_grad();
  total.backward();
  m.adam.step();
  ++m.steps;
  VaeLossValues v = values(t, n);
  v.total = total.item<double>();
  v.anchor = anchor_term.item<double>();
  return v;
}

VaeLossValues VaeTrainer::evaluate(const float* depth, int n) {
  Impl& m = *impl_;
  torch::NoGradGuard no_grad;
  m.vae->eval();
  // Always fp32: evaluation losses compare across precisions and machines.
  return values(m.loss_of(depth, n, height_, width_, /*sample=*/false, /*mixed=*/false), n);
}

void VaeTrainer::reconstruct(const float* depth, int n, float* filtered, float* recon) {
  Impl& m = *impl_;
  m.prepare(depth, n, height_, width_, false);
  std::copy(m.targets.begin(), m.targets.end(), filtered);
  torch::NoGradGuard no_grad;
  m.vae->eval();
  const torch::Tensor x =
      torch::from_blob(const_cast<float*>(m.inputs(depth, n, height_, width_)),
                       {n, 1, height_, width_}, torch::TensorOptions().dtype(torch::kFloat32));
  const torch::Tensor r = m.vae->forward(x, false).reconstruction.contiguous();
  std::copy(r.data_ptr<float>(), r.data_ptr<float>() + r.numel(), recon);
}

std::vector<std::uint8_t> VaeTrainer::checkpoint() const {
  // [u64 steps][u64 model size][model blob][optimizer blob]
  const auto model = nets::save_module(*impl_->vae, impl_->vae->architecture());
  const auto optim = nets::save_optimizer(impl_->adam);
  std::vector<std::uint8_t> out(16);
  const std::uint64_t steps = static_cast<std::uint64_t>(impl_->steps), size = model.size();
  std::memcpy(out.data(), &steps, 8);
  std::memcpy(out.data() + 8, &size, 8);
  out.insert(out.end(), model.begin(), model.end());
  out.insert(out.end(), optim.begin(), optim.end());
  return out;
}

void VaeTrainer::restore(const std::vector<std::uint8_t>& ck) {
  std::uint64_t steps = 0, size = 0;
  if (ck.size() < 16)
    throw nets::BlobError("VAE checkpoint of " + std::to_string(ck.size()) + " bytes is truncated");
  std::memcpy(&steps, ck.data(), 8);
  std::memcpy(&size, ck.data() + 8, 8);
  if (size > ck.size() - 16) throw nets::BlobError("VAE checkpoint is truncated (model part)");
  const std::vector<std::uint8_t> model(ck.begin() + 16, ck.begin() + 16 + static_cast<long>(size));
  const std::vector<std::uint8_t> optim(ck.begin() + 16 + static_cast<long>(size), ck.end());
  nets::load_module(*impl_->vae, impl_->vae->architecture(), model);
  nets::load_optimizer(impl_->adam, optim);
  impl_->steps = static_cast<std::int64_t>(steps);
}

std::vector<std::uint8_t> VaeTrainer::model_blob() const {
  return nets::save_module(*impl_->vae, impl_->vae->architecture());
}

void VaeTrainer::load_model(const std::vector<std::uint8_t>& bytes) {
  nets::load_module(*impl_->vae, impl_->vae->architecture(), nets::vae_model_blob(bytes));
}

std::vector<std::uint8_t> VaeTrainer::encoder_blob() const {
  return nets::save_module(*impl_->vae->encoder, impl_->vae->encoder->architecture());
}

std::string VaeTrainer::encoder_architecture() const { return impl_->vae->encoder->architecture(); }

std::int64_t VaeTrainer::steps() const { return impl_->steps; }

const char* VaeTrainer::precision() const { return impl_->bf16 ? "bf16" : "fp32"; }

void VaeTrainer::seed_global_rng(std::uint64_t seed) { torch::manual_seed(seed); }

std::vector<std::uint8_t> VaeTrainer::global_rng_state() {
  const torch::Tensor state = at::detail::getDefaultCPUGenerator().get_state();
  const auto* g = state.data_ptr<std::uint8_t>();
  return std::vector<std::uint8_t>(g, g + state.numel());
}

void VaeTrainer::set_global_rng_state(const std::vector<std::uint8_t>& bytes) {
  torch::Tensor state = torch::empty({static_cast<long>(bytes.size())}, torch::kUInt8);
  std::copy(bytes.begin(), bytes.end(), state.data_ptr<std::uint8_t>());
  at::Generator generator = at::detail::getDefaultCPUGenerator();
  generator.set_state(state);
}

void VaeTrainer::set_threads(int threads) {
  const int n = threads > 0 ? threads : static_cast<int>(std::thread::hardware_concurrency());
  at::set_num_threads(std::max(1, n));
}

bool configure_denoising(VaeTrainer& trainer, const Config& cfg, double max_range_m,
                         std::uint64_t seed) {
  if (!cfg.vae.denoise) return false;
  sim::CameraModel camera;
  camera.width = trainer.width();
  camera.height = trainer.height();
  camera.hfov_rad = cfg.sim.camera_hfov_rad;
  camera.min_range_m = cfg.sim.camera_min_range_m;
  camera.max_range_m = max_range_m;
  trainer.set_input_noise(depth_sensor_params(cfg.sim), camera, seed);
  return true;
}

}  // namespace navrl::learner
