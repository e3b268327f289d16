#include "learner/vae_finetune.h"

#include <iomanip>
#include <sstream>

namespace navrl::learner {

VaeFinetuneJob::~VaeFinetuneJob() {
  if (job_.valid()) job_.wait();
}

bool VaeFinetuneJob::due(std::uint64_t iteration, const DepthReservoir& reservoir) const {
  return cfg_.vae_every > 0 && iteration % static_cast<std::uint64_t>(cfg_.vae_every) == 0 &&
         reservoir.size() >= static_cast<std::size_t>(cfg_.vae_batch) && !running();
}

void VaeFinetuneJob::start(const DepthReservoir& reservoir, std::mt19937_64& rng) {
  vae_.set_anchor();
  const std::size_t bs = static_cast<std::size_t>(cfg_.vae_batch);
  const std::size_t steps = static_cast<std::size_t>(cfg_.vae_steps);
  const std::size_t px = reservoir.pixels();
  batches_.resize(steps * bs * px);
  reservoir.sample(steps * bs, rng, batches_.data());
  const double anchor = cfg_.vae_anchor;
  job_ = std::async(std::launch::async, [this, bs, steps, px, anchor] {
    VaeLossValues last{};
    for (std::size_t step = 0; step < steps; ++step) {
      last = vae_.finetune_step(batches_.data() + step * bs * px, static_cast<int>(bs), anchor);
    }
    return last;
  });
}

std::optional<VaeLossValues> VaeFinetuneJob::finish(bool wait) {
  if (!job_.valid()) return std::nullopt;
  if (!wait && job_.wait_for(std::chrono::seconds(0)) != std::future_status::ready) {
    return std::nullopt;
  }
  const VaeLossValues v = job_.get();
  ++rounds_;
  return v;
}

void ReturnByEncoder::add(std::uint64_t encoder_version, double episode_return) {
  auto& [sum, n] = sums_[encoder_version];
  sum += episode_return;
  ++n;
}

std::string ReturnByEncoder::describe(std::uint64_t encoder_version) const {
  const auto it = sums_.find(encoder_version);
  if (it == sums_.end() || it->second.second == 0) return "-";
  std::ostringstream os;
  os << std::fixed << std::setprecision(1) << it->second.first / it->second.second << " ("
     << it->second.second << " episodes)";
  return os.str();
}

}  // namespace navrl::learner
