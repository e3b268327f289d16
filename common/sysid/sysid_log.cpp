// Experience logs -> sysid segments (sysid.h, read_experience_log).
#include <Eigen/Geometry>
#include <algorithm>
#include <map>
#include <stdexcept>

#include "experience_chunkPubSubTypes.h"
#include "log/experience_log.h"
#include "messages/cdr.h"
#include "messages/experience_layout.h"
#include "sim/observation_layout.h"
#include "sysid/sysid.h"

namespace navrl::sysid {

SysidData read_experience_log(const std::string& path, const sim::ActionScale& scale,
                              double step_s) {
  const log::LogReader reader(path);
  // Chunks per actor in sequence order; invalid ones are counted and skipped.
  std::map<std::uint32_t, std::map<std::uint64_t, msg::ExperienceChunkV2>> chunks;
  std::size_t bad = 0;
  log::LogFilter filter;
  filter.topic_suffixes = {"experience"};
  reader.for_each(filter, [&](const log::LogMessage& m) {
    msg::ExperienceChunkV2 c;
    if (!messages::from_cdr<msg::ExperienceChunkV2PubSubType>(m.data.data(), m.data.size(), c) ||
        !messages::check_chunk(c).empty() || c.obs_dim() < static_cast<std::uint32_t>(kStateDim) ||
        c.act_dim() != static_cast<std::uint32_t>(kActionDim)) {
      ++bad;
      return true;
    }
    chunks[c.actor_id()][c.sequence_number()] = std::move(c);
    return true;
  });
  if (chunks.empty()) {
    throw std::runtime_error("sysid: '" + path + "' holds no valid experience chunks (" +
                             std::to_string(bad) +
                             " invalid); record a run with `navrl record --topics experience`");
  }
  const double limit[3] = {scale.u_max_mps, scale.w_max_mps, scale.r_max_radps};
  SysidData data;
  data.source = path;
  for (const auto& [actor, seq] : chunks) {
    // One open segment per env; `fresh[b]`: it begins at an episode start (drone at rest).
    std::vector<Segment> open;
    std::vector<bool> fresh;
    std::uint64_t expected = 0;
    auto close = [&](std::size_t b) {
      if (open[b].size() >= 3) data.segments.push_back(std::move(open[b]));
      open[b] = Segment{};
    };
    for (const auto& [number, c] : seq) {
      const std::size_t B = c.num_envs(), T = c.num_steps(), D = c.obs_dim();
      if (open.size() != B || number != expected) {  // first chunk, or chunks missing
        for (std::size_t b = 0; b < open.size(); ++b) close(b);
        open.assign(B, Segment{});
        fresh.assign(B, number == 0);  // chunk 0 starts with freshly reset envs
      }
      expected = number + 1;
      for (std::size_t t = 0; t < T; ++t) {
        for (std::size_t b = 0; b < B; ++b) {
          const float* s = c.obs().data() + (t * B + b) * D;
          const float* a = c.action().data() + (t * B + b) * kActionDim;
          const Eigen::Quaterniond q(s[6], s[7], s[8], s[9]);
          const Eigen::Vector3d v_W = q.normalized() * Eigen::Vector3d(s[3], s[4], s[5]);
          const Eigen::Vector3d x_W = q.normalized() * Eigen::Vector3d::UnitX();
          const double yaw = std::atan2(x_W.y(), x_W.x());
          const double meas[3] = {v_W.x() * std::cos(yaw) + v_W.y() * std::sin(yaw), v_W.z(),
                                  static_cast<double>(s[12])};
          Segment& seg = open[b];
          if (seg.size() == 0) {
            for (int k = 0; k < kAxes; ++k)
              seg.before[k] =
                  fresh[b] ? 0.0 : std::clamp(static_cast<double>(a[k]), -1.0, 1.0) * limit[k];
          }
          seg.t.push_back(seg.size() == 0 ? 0.0 : seg.t.back() + step_s);
          for (int k = 0; k < kAxes; ++k) {
            seg.cmd[static_cast<std::size_t>(k)].push_back(
                std::clamp(static_cast<double>(a[k]), -1.0, 1.0) * limit[k]);
            seg.meas[static_cast<std::size_t>(k)].push_back(meas[k]);
          }
          const std::size_t i = t * B + b;
          if (c.terminated()[i] || c.truncated()[i]) {
            close(b);
            fresh[b] = true;
          }
        }
      }
    }
    for (std::size_t b = 0; b < open.size(); ++b) close(b);
  }
  if (data.segments.empty()) {
    throw std::runtime_error("sysid: '" + path + "': no env flew 3 steps in a row");
  }
  return data;
}

}  // namespace navrl::sysid
