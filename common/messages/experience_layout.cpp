#include "messages/experience_layout.h"

#include <cmath>
#include <vector>

#include "util/hash.h"

namespace navrl::messages {
namespace {

template <class T>
std::uint32_t crc_of(std::uint32_t crc, const std::vector<T>& v) {
  return crc32_update(crc, v.data(), v.size() * sizeof(T));
}

std::string size_error(const char* name, std::size_t got, std::size_t want) {
  return std::string("tensor '") + name + "' has " + std::to_string(got) + " elements, expected " +
         std::to_string(want);
}

bool all_finite(const std::vector<float>& v) {
  for (float x : v) {
    if (!std::isfinite(x)) return false;
  }
  return true;
}

bool all_flags(const std::vector<std::uint8_t>& v) {
  for (std::uint8_t x : v) {
    if (x > 1) return false;
  }
  return true;
}
}  // namespace

void resize_chunk(msg::ExperienceChunkV2& c, const ChunkShape& s) {
  const std::size_t tb = std::size_t{s.num_steps} * s.num_envs;
  c.num_steps(s.num_steps);
  c.num_envs(s.num_envs);
  c.obs_dim(s.obs_dim);
  c.act_dim(s.act_dim);
  c.obs().assign(tb * s.obs_dim, 0.f);
  c.action().assign(tb * s.act_dim, 0.f);
  c.action_mean().assign(tb * s.act_dim, 0.f);
  c.action_log_std().assign(s.act_dim, 0.f);
  c.log_prob().assign(tb, 0.f);
  c.value().assign(tb, 0.f);
  c.reward().assign(tb, 0.f);
  c.terminated().assign(tb, 0);
  c.truncated().assign(tb, 0);
  c.last_obs().assign(std::size_t{s.num_envs} * s.obs_dim, 0.f);
  c.last_value().assign(s.num_envs, 0.f);
  c.rnn_units(s.rnn_units);
  c.rnn_state().assign(s.rnn_state_size(), 0.f);
}

ChunkShape shape_of(const msg::ExperienceChunkV2& c) {
  return ChunkShape{c.num_steps(), c.num_envs(), c.obs_dim(), c.act_dim(), c.rnn_units()};
}

std::uint32_t chunk_checksum(const msg::ExperienceChunkV2& c) {
  std::uint32_t crc = 0;
  crc = crc_of(crc, c.obs());
  crc = crc_of(crc, c.action());
  crc = crc_of(crc, c.action_mean());
  crc = crc_of(crc, c.action_log_std());
  crc = crc_of(crc, c.log_prob());
  crc = crc_of(crc, c.value());
  crc = crc_of(crc, c.reward());
  crc = crc_of(crc, c.terminated());
  crc = crc_of(crc, c.truncated());
  crc = crc_of(crc, c.last_obs());
  crc = crc_of(crc, c.last_value());
  crc = crc_of(crc, c.rnn_state());
  return crc;
}

void seal_chunk(msg::ExperienceChunkV2& c) { c.checksum(chunk_checksum(c)); }

std::size_t chunk_payload_bytes(const ChunkShape& s) {
  const std::size_t tb = std::size_t{s.num_steps} * s.num_envs;
  const std::size_t floats =
      tb * (s.obs_dim + 2 * s.act_dim + 3) + s.act_dim + std::size_t{s.num_envs} * (s.obs_dim + 1);
  return (floats + s.rnn_state_size()) * sizeof(float) + 2 * tb;
}

std::string check_chunk(const msg::ExperienceChunkV2& c, const ChunkShape* expected) {
  const ChunkShape s = shape_of(c);
  if (s.num_steps == 0 || s.num_envs == 0 || s.obs_dim == 0 || s.act_dim == 0) {
    return "zero dimension (T=" + std::to_string(s.num_steps) +
           ", B=" + std::to_string(s.num_envs) + ", obs_dim=" + std::to_string(s.obs_dim) +
           ", act_dim=" + std::to_string(s.act_dim) + ")";
  }
  // Bound each dimension before multiplying: they come off the wire, and a crafted product
  // could wrap around size_t and pass the size checks below.
  constexpr std::uint32_t kMaxDim = 1u << 16;
  if (s.num_steps > kMaxDim || s.num_envs > kMaxDim || s.obs_dim > kMaxDim || s.act_dim > kMaxDim ||
      s.rnn_units > kMaxDim) {
    return "dimension above " + std::to_string(kMaxDim) + " (T=" + std::to_string(s.num_steps) +
           ", B=" + std::to_string(s.num_envs) + ", obs_dim=" + std::to_string(s.obs_dim) +
           ", act_dim=" + std::to_string(s.act_dim) + ", rnn_units=" + std::to_string(s.rnn_units) +
           ")";
  }
  if (expected && (s.num_steps != expected->num_steps || s.num_envs != expected->num_envs ||
                   s.obs_dim != expected->obs_dim || s.act_dim != expected->act_dim ||
                   s.rnn_units != expected->rnn_units)) {
    return "shape T=" + std::to_string(s.num_steps) + " B=" + std::to_string(s.num_envs) +
           " obs_dim=" + std::to_string(s.obs_dim) + " act_dim=" + std::to_string(s.act_dim) +
           " rnn_units=" + std::to_string(s.rnn_units) +
           ", expected T=" + std::to_string(expected->num_steps) +
           " B=" + std::to_string(expected->num_envs) +
           " obs_dim=" + std::to_string(expected->obs_dim) +
           " act_dim=" + std::to_string(expected->act_dim) +
           " rnn_units=" + std::to_string(expected->rnn_units);
  }
  const std::size_t tb = std::size_t{s.num_steps} * s.num_envs;
  struct Expect {
    const char* name;
    std::size_t got, want;
  };
  const Expect sizes[] = {
      {"obs", c.obs().size(), tb * s.obs_dim},
      {"action", c.action().size(), tb * s.act_dim},
      {"action_mean", c.action_mean().size(), tb * s.act_dim},
      {"action_log_std", c.action_log_std().size(), s.act_dim},
      {"log_prob", c.log_prob().size(), tb},
      {"value", c.value().size(), tb},
      {"reward", c.reward().size(), tb},
      {"terminated", c.terminated().size(), tb},
      {"truncated", c.truncated().size(), tb},
      {"last_obs", c.last_obs().size(), std::size_t{s.num_envs} * s.obs_dim},
      {"last_value", c.last_value().size(), s.num_envs},
      {"rnn_state", c.rnn_state().size(), s.rnn_state_size()},
  };
  for (const Expect& e : sizes) {
    if (e.got != e.want) return size_error(e.name, e.got, e.want);
  }
  if (chunk_checksum(c) != c.checksum()) return "checksum mismatch (corrupted payload)";
  const std::pair<const char*, const std::vector<float>*> floats[] = {
      {"obs", &c.obs()},
      {"action", &c.action()},
      {"action_mean", &c.action_mean()},
      {"action_log_std", &c.action_log_std()},
      {"log_prob", &c.log_prob()},
      {"value", &c.value()},
      {"reward", &c.reward()},
      {"last_obs", &c.last_obs()},
      {"last_value", &c.last_value()},
      {"rnn_state", &c.rnn_state()}};
  for (const auto& [name, v] : floats) {
    if (!all_finite(*v)) return std::string("tensor '") + name + "' has a non-finite value";
  }
  if (!all_flags(c.terminated()) || !all_flags(c.truncated())) {
    return "terminated/truncated flags must be 0 or 1";
  }
  return "";
}

void resize_depth_frame(msg::DepthFrame& f, std::uint32_t width, std::uint32_t height) {
  f.width(width);
  f.height(height);
  f.depth_mm().assign(std::size_t{width} * height, 0);
}

std::uint32_t depth_checksum(const msg::DepthFrame& f) { return crc_of(0, f.depth_mm()); }

void seal_depth_frame(msg::DepthFrame& f) { f.checksum(depth_checksum(f)); }

std::string check_depth_frame(const msg::DepthFrame& f) {
  if (f.width() == 0 || f.height() == 0) return "zero image size";
  const std::size_t want = std::size_t{f.width()} * f.height();
  if (f.depth_mm().size() != want) return size_error("depth_mm", f.depth_mm().size(), want);
  if (f.max_range_mm() == 0) return "max_range_mm is 0";
  if (depth_checksum(f) != f.checksum()) return "checksum mismatch (corrupted payload)";
  return "";
}

}  // namespace navrl::messages
