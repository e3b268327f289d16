// `navrl bench nets` (DESIGN.md §3): images/s per core of the VAE encoder (libtorch's module
// forward vs the fast path) at both presets and batch 1/8/32 with the fast path's share of the
// core's measured multiply-add peak, VAE training images/s (one core in fp32 and bf16, then all
// cores), and actor-critic forward/backward, pinned to one core.
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <iomanip>
#include <iostream>
#include <random>
#include <sstream>

#include "cli/app.h"
#include "learner/bench_nets.h"
#include "learner/vae_trainer.h"
#include "nets/actor_critic.h"
#include "nets/encoder_inference.h"
#include "nets/net_blob.h"
#include "nets/roofline.h"
#include "nets/vae.h"
#include "sim/observation_layout.h"
#include "util/cpu_affinity.h"
#include "util/json.h"

namespace navrl::learner {
namespace {

using Clock = std::chrono::steady_clock;

// Runs `fn` (one call = `per_call` items) at least 3 times and `seconds` long; items/s.
template <class Fn>
double rate(Fn fn, int per_call, double seconds) {
  fn();  // warm-up: allocations, first-touch pages
  int calls = 0;
  const auto t0 = Clock::now();
  double s = 0;
  while (calls < 3 || s < seconds) {
    fn();
    ++calls;
    s = std::chrono::duration<double>(Clock::now() - t0).count();
  }
  return calls * per_call / s;
}

int run_bench_nets(double seconds, const std::string& json) {
  const std::vector<int> allowed_at_start = allowed_cores();
  pin_to_core(current_core(), "bench nets");
  at::set_num_threads(1);
  JsonObject js;
  std::cout << "one core, pinned; images/s (higher is better)\n"
            << std::left << std::setw(16) << "what" << std::setw(10) << "image" << std::right
            << std::setw(7) << "batch" << std::setw(12) << "libtorch" << std::setw(12) << "fast"
            << std::setw(10) << "ratio" << std::setw(12) << "fast bf16" << std::setw(10)
            << "bf16/fp32"
            << "\n";
  // The bf16 column only where the CPU has AVX512-BF16 (actor.encoder_precision auto = bf16).
  const bool bf16 = nets::encoder_precision("auto") == nets::EncoderPrecision::kBf16;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  const nets::CorePeak peak = nets::measure_core_peak(seconds);
  std::ostringstream roofline;  // printed after the encoder rows
  for (auto [preset, h, w] : {std::tuple{"thesis", 270, 480}, std::tuple{"fast", 72, 128}}) {
    torch::manual_seed(1);
    nets::VaeEncoder enc(h, w);
    const auto blob = nets::save_module(*enc, enc->architecture());
    auto ref = nets::make_torch_encoder(blob, h, w);
    auto fast = nets::make_fast_encoder(blob, h, w);
    auto fast_bf16 =
        bf16 ? nets::make_fast_encoder(blob, h, w, nets::EncoderPrecision::kBf16) : nullptr;
    double best_fast = 0, best_bf16 = 0;  // over the batch sizes
    for (int batch : {1, 8, 32}) {
      std::vector<float> depth(static_cast<std::size_t>(batch) * h * w);
      for (float& v : depth) v = u(rng);
      std::vector<float> mu(static_cast<std::size_t>(batch) * kLatentDim);
      const double t = rate([&] { ref->mu(depth.data(), batch, mu.data()); }, batch, seconds);
      const double f = rate([&] { fast->mu(depth.data(), batch, mu.data()); }, batch, seconds);
      const double fb =
          bf16 ? rate([&] { fast_bf16->mu(depth.data(), batch, mu.data()); }, batch, seconds) : 0;
      std::cout << std::left << std::setw(16) << "encoder mu" << std::setw(10)
                << (std::to_string(w) + "x" + std::to_string(h)) << std::right << std::setw(7)
                << batch << std::fixed << std::setprecision(1) << std::setw(12) << t
                << std::setw(12) << f << std::setprecision(2) << std::setw(9) << f / t << "x";
      if (bf16) {
        std::cout << std::setprecision(1) << std::setw(12) << fb << std::setprecision(2)
                  << std::setw(9) << fb / f << "x";
      } else {
        std::cout << std::setw(12) << "-" << std::setw(10) << "-";
      }
      std::cout << "  (" << fast->name() << ")\n" << std::flush;
      const std::string sfx =
          std::string("_") + preset + (batch == 1 ? "" : "_b" + std::to_string(batch));
      js.add("encoder_torch_img_per_s" + sfx, t);
      js.add("encoder_fast_img_per_s" + sfx, f);
      if (bf16) js.add("encoder_bf16_img_per_s" + sfx, fb);
      best_fast = std::max(best_fast, f);
      best_bf16 = std::max(best_bf16, fb);
    }
    const double gflop = 2 * nets::encoder_multiply_adds(nets::fold_encoder(blob, h, w)) / 1e9;
    js.add(std::string("encoder_gflop_per_img_") + preset, gflop);
    roofline << std::left << std::setw(16) << "encoder mu" << std::setw(10)
             << (std::to_string(w) + "x" + std::to_string(h)) << std::right << std::fixed
             << std::setprecision(3) << gflop << " GFLOP per image; at the best batch";
    // Shares only against a peak this CPU has (0 where its instructions are missing).
    const auto share = [&](const char* what, double img_per_s, double peak_gflops,
                           const std::string& key) {
      if (peak_gflops <= 0) return;
      const double s = img_per_s * gflop / peak_gflops;
      roofline << ", " << what << " " << std::setprecision(0) << img_per_s * gflop
               << " GFLOP/s = " << std::setprecision(0) << 100 * s << " %";
      js.add(key + preset, s);
    };
    share("fast", best_fast, peak.fp32_gflops, "encoder_fast_share_of_fp32_peak_");
    if (bf16) share("bf16", best_bf16, peak.bf16_gflops, "encoder_bf16_share_of_bf16_peak_");
    roofline << "\n";
  }
  if (peak.fp32_gflops > 0) {
    std::cout << "one core's measured multiply-add peak: fp32 FMA " << std::setprecision(0)
              << peak.fp32_gflops << " GFLOP/s";
    if (peak.bf16_gflops > 0) std::cout << ", bf16 dot " << peak.bf16_gflops << " GFLOP/s";
    std::cout << "\n" << roofline.str() << std::flush;
    js.add("core_peak_fp32_gflops", peak.fp32_gflops);
    if (peak.bf16_gflops > 0) js.add("core_peak_bf16_gflops", peak.bf16_gflops);
  }
  // VAE training with the default loss (BCE, depth-weighted, edge, KL; IP-Basic targets made
  // in the step): fast preset batch 32, thesis preset batch 8, fp32 and (where the CPU has it)
  // bf16 mixed precision on this one core, then vae.precision's default on all of this
  // process's cores (issue #19's figure: vae_train_img_per_s_thesis).
  const auto vae_rate = [&](int h, int w, int batch, const char* precision) {
    VaeConfig cfg;
    cfg.precision = precision;
    VaeTrainer trainer(h, w, cfg, 1);
    std::vector<float> depth(static_cast<std::size_t>(batch) * h * w);
    for (float& v : depth) v = u(rng);
    return rate([&] { trainer.train_step(depth.data(), batch); }, batch, seconds);
  };
  for (auto [preset, h, w, batch] :
       {std::tuple{"fast", 72, 128, 32}, std::tuple{"thesis", 270, 480, 8}}) {
    const double f = vae_rate(h, w, batch, "fp32");
    const double b = bf16 ? vae_rate(h, w, batch, "bf16") : 0;
    std::cout << std::left << std::setw(16) << "VAE train step" << std::setw(10)
              << (std::to_string(w) + "x" + std::to_string(h)) << std::right << std::setw(7)
              << batch << std::setw(12) << "-" << std::fixed << std::setprecision(1)
              << std::setw(12) << f << std::setw(10) << "-";
    if (bf16) {
      std::cout << std::setw(12) << b << std::setprecision(2) << std::setw(9) << b / f << "x";
    } else {
      std::cout << std::setw(12) << "-" << std::setw(10) << "-";
    }
    std::cout << "  (images/s, fp32 and bf16 mixed precision)\n" << std::flush;
    js.add(std::string("vae_train_img_per_s_") + preset + "_1core_fp32", f);
    if (bf16) js.add(std::string("vae_train_img_per_s_") + preset + "_1core_bf16", b);
  }
  {
    const std::vector<int>& cores = allowed_at_start;
    pin_to_cores(cores, "bench nets");
    at::set_num_threads(static_cast<int>(cores.size()));
    for (auto [preset, h, w, batch] :
         {std::tuple{"fast", 72, 128, 32}, std::tuple{"thesis", 270, 480, 8}}) {
      const double r = vae_rate(h, w, batch, "auto");
      std::cout << std::left << std::setw(16) << "VAE train step" << std::setw(10)
                << (std::to_string(w) + "x" + std::to_string(h)) << std::right << std::setw(7)
                << batch << std::setprecision(1) << std::setw(12) << r << "   (images/s, "
                << cores.size() << " cores, vae.precision auto = " << (bf16 ? "bf16" : "fp32")
                << ")\n"
                << std::flush;
      js.add(std::string("vae_train_img_per_s_") + preset, r);
    }
    pin_to_core(cores.front(), "bench nets");
    at::set_num_threads(1);
  }
  // Actor-critic: inference for an actor (batch 64) and a PPO minibatch step (1024).
  {
    nets::ActorCritic ac;
    torch::optim::Adam adam(ac->parameters(), 1e-3);
    const torch::Tensor obs64 = torch::randn({64, kObsDim});
    const torch::Tensor obs1024 = torch::randn({1024, kObsDim});
    double fwd = 0;
    {
      torch::NoGradGuard g;
      fwd = rate([&] { ac->forward(obs64); }, 64, seconds);
    }
    const double bwd = rate(
        [&] {
          const auto out = ac->forward(obs1024);
          adam.zero_grad();
          (out.mean.pow(2).sum() + out.value.pow(2).sum()).backward();
          adam.step();
        },
        1024, seconds);
    std::cout << std::left << std::setw(16) << "actor-critic" << std::setw(10) << "77" << std::right
              << std::setw(7) << 64 << std::setprecision(0) << std::setw(12) << fwd
              << "   (observations/s, forward)\n"
              << std::left << std::setw(16) << "actor-critic" << std::setw(10) << "77" << std::right
              << std::setw(7) << 1024 << std::setw(12) << bwd
              << "   (samples/s, forward + backward + Adam)\n";
    js.add("actor_critic_forward_obs_per_s", fwd);
    js.add("actor_critic_train_samples_per_s", bwd);
  }
  // Recurrent PPO's minibatch (ppo.horizon 8 x 64 sequences = ppo.minibatch 512 rows, a
  // 64-unit GRU): BPTT forward + backward by ActorCritic::sequence, against the MLP on the
  // same rows. The multiply-adds per row of one training pass (forward, weight gradients and
  // input gradients, none for the observation) are the GRU's 1.83x the MLP's: its state
  // widens the first layer to 77 + 64 inputs and needs input gradients there, and the cell
  // adds 3 x 64 x (77 + 64) (mac_ratio below). What the measured ratio has beyond that is the
  // recurrence's small per-step products. (A hand-written scan, one autograd node with its
  // own backward, measured 0.95-1.14x this sequence(): dispatch is not where the time goes.)
  {
    constexpr int kT = 8, kS = 64, kH = 64;
    constexpr double kMlpMacs = kObsDim * 256 + 256 * 128 + 128 * 64 + 64 * (kActionDim + 1);
    constexpr double kGruMacs = kMlpMacs + kH * 256 + 3 * kH * (kObsDim + kH);
    const double mac_ratio = (3 * kGruMacs - 3 * kH * kObsDim) / (3 * kMlpMacs - kObsDim * 256);
    torch::manual_seed(1);
    nets::ActorCritic gru_ac(0.0, kH), mlp_ac;
    const torch::Tensor obs = torch::randn({kT * kS, kObsDim});
    const torch::Tensor h0 = torch::randn({kS, kH});
    torch::Tensor reset = torch::zeros({kT * kS}, torch::kUInt8);
    reset.slice(0, 3 * kS, 3 * kS + kS / 8).fill_(1);  // some episodes end inside the window
    const auto train = [&](nets::ActorCritic& ac, const nets::PolicyOutput& out) {
      ac->zero_grad();
      (out.mean.pow(2).sum() + out.value.pow(2).sum()).backward();
    };
    const double seq =
        rate([&] { train(gru_ac, gru_ac->sequence(obs, h0, reset)); }, kT * kS, seconds);
    const double mlp = rate([&] { train(mlp_ac, mlp_ac->forward(obs)); }, kT * kS, seconds);
    std::cout << std::left << std::setw(16) << "GRU BPTT" << std::setw(10) << "8x64" << std::right
              << std::setw(7) << kT * kS << std::setprecision(0) << std::setw(12) << seq
              << "   (samples/s, forward + backward, sequence())\n"
              << std::left << std::setw(16) << "MLP same rows" << std::setw(10) << "77"
              << std::right << std::setw(7) << kT * kS << std::setw(12) << mlp
              << "   (samples/s, forward + backward; the GRU takes " << std::setprecision(2)
              << mlp / seq << "x as long, its multiply-adds are " << mac_ratio << "x)\n";
    js.add("gru_bptt_samples_per_s", seq);
    js.add("mlp_same_rows_samples_per_s", mlp);
  }
  if (!json.empty()) {
    js.write(json);
    std::cerr << "bench nets: wrote " << json << "\n";
  }
  return 0;
}

}  // namespace

void register_bench_nets(cli::CommandRegistry& registry) {
  CLI::App& bench = registry.group("bench", "benchmarks that print a table (and --json)");
  auto seconds = std::make_shared<double>(1.0);
  auto json = std::make_shared<std::string>();
  CLI::App& nets =
      registry.add(&bench, "nets", "encoder, VAE training and actor-critic speed per core",
                   [=](const Config&) { return run_bench_nets(*seconds, *json); });
  nets.add_option("--seconds", *seconds, "measuring time per row [s]")
      ->check(CLI::Range(0.01, 600.0));
  nets.add_option("--json", *json, "also write a flat JSON object");
}

}  // namespace navrl::learner
