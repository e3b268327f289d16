#pragma once
// Trains the depth VAE (thesis §5.2, §8.1): raw normalised depth in, IP-Basic-filtered
// targets and edge masks made on the fly, the configured loss, Adam. Used by `navrl
// vae-train` and, for fine-tuning during RL, by the learner. Torch-free header (pimpl).

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "config/config.h"
#include "sim/depth_sensor.h"

namespace navrl::learner {

struct VaeLossValues {
  double total = 0, reconstruction = 0, edge = 0, kl = 0;
  double anchor = 0;  // fine-tuning only: |mu - mu_anchor|^2 per image (before its weight)
  int images = 0;
};

class VaeTrainer {
 public:
  // max_range_m: the depth that normalises to 1 (IP-Basic's bilateral sigma is in metres).
  VaeTrainer(int height, int width, const VaeConfig& config, std::uint64_t seed,
             double max_range_m = 10.0);
  ~VaeTrainer();
  VaeTrainer(const VaeTrainer&) = delete;
  VaeTrainer& operator=(const VaeTrainer&) = delete;

  // Denoising (VaeConfig::denoise): from now on every input image passes through this noise
  // model (drawn from a generator seeded by `seed`) while its target stays IP-Basic of the
  // clean image. The camera must match the trainer's image size.
  void set_input_noise(const sim::DepthSensorParams& noise, const sim::CameraModel& camera,
                       std::uint64_t seed);

  // One Adam step on `n` images depth[n][H][W] (normalised); returns the batch's losses.
  VaeLossValues train_step(const float* depth, int n);
  // Fine-tuning step (DESIGN.md §6): the loss plus anchor_weight * |mu(d) - mu_anchor(d)|^2
  // per image, mu_anchor from the encoder frozen by the last set_anchor().
  VaeLossValues finetune_step(const float* depth, int n, double anchor_weight);
  // Freezes a copy of the current encoder as the anchor of finetune_step().
  void set_anchor();
  // Losses without gradients, decoding mu (evaluation mode).
  VaeLossValues evaluate(const float* depth, int n);
  // filtered[n][H][W] = IP-Basic target, recon[n][H][W] = reconstruction from mu.
  void reconstruct(const float* depth, int n, float* filtered, float* recon);

  // Model + optimiser + step counter, bit-exact round trip.
  std::vector<std::uint8_t> checkpoint() const;
  void restore(const std::vector<std::uint8_t>& checkpoint);
  // The VAE's parameters alone (no optimiser): what vae-train exports and the learner loads.
  std::vector<std::uint8_t> model_blob() const;
  // Loads parameters from a model blob or a full checkpoint (its optimiser state is ignored);
  // throws nets::BlobError for another architecture or a corrupt file.
  void load_model(const std::vector<std::uint8_t>& bytes);
  // The encoder alone, for actors (WeightsKind ENCODER; nets::encoder_architecture).
  std::vector<std::uint8_t> encoder_blob() const;
  std::string encoder_architecture() const;
  std::int64_t steps() const;
  // Seeds libtorch's global generator (the reparametrisation noise), for reproducible runs.
  static void seed_global_rng(std::uint64_t seed);
  // That generator's state, for checkpoints (a resumed sync run draws the same noise);
  // set_global_rng_state throws c10::Error for bytes that are no generator state.
  static std::vector<std::uint8_t> global_rng_state();
  static void set_global_rng_state(const std::vector<std::uint8_t>& bytes);
  // libtorch intra-op threads for this process (0: one per core). Libtorch picks one per
  // physical core by default, which is 1 on a 2-vCPU machine.
  static void set_threads(int threads);
  // "bf16" (mixed precision) or "fp32": vae.precision resolved for this CPU.
  const char* precision() const;
  int height() const { return height_; }
  int width() const { return width_; }

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
  int height_, width_;
};

// vae.denoise: makes `trainer` denoise with the sim.depth_noise model of `cfg` over a camera
// of the trainer's size reaching `max_range_m`. Returns whether denoising is on.
bool configure_denoising(VaeTrainer& trainer, const Config& cfg, double max_range_m,
                         std::uint64_t seed);

}  // namespace navrl::learner
