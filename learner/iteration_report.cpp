#include "learner/iteration_report.h"

#include <algorithm>
#include <iomanip>
#include <sstream>

#include "util/duration.h"
#include "util/json.h"

namespace navrl::learner {

namespace {

std::uint64_t dropped(const IterationReport& r, const std::string& reason) {
  const auto it = r.dropped_chunks.find(reason);
  return it == r.dropped_chunks.end() ? 0 : it->second;
}

std::uint64_t dropped_total(const IterationReport& r) {
  std::uint64_t n = 0;
  for (const auto& [reason, count] : r.dropped_chunks) n += count;
  return n;
}

}  // namespace

const std::vector<std::string>& metrics_columns() {
  static const std::vector<std::string> columns = {"iteration",
                                                   "wall_s",
                                                   "env_steps",
                                                   "level",
                                                   "timeout_rate",
                                                   "goal_reached_rate",
                                                   "collision_rate",
                                                   "out_of_bounds_rate",
                                                   "mean_return",
                                                   "mean_length",
                                                   "episodes",
                                                   "level_success_rate",
                                                   "level_episodes",
                                                   "policy_version",
                                                   "encoder_version",
                                                   "actor_loss",
                                                   "critic_loss",
                                                   "bounds_loss",
                                                   "entropy",
                                                   "sigma_forward",
                                                   "sigma_vertical",
                                                   "sigma_yaw",
                                                   "mean_abs_mu_forward",
                                                   "mean_abs_mu_vertical",
                                                   "mean_abs_mu_yaw",
                                                   "kl",
                                                   "kl_first_epoch",
                                                   "kl_behaviour",
                                                   "clip_fraction",
                                                   "grad_norm",
                                                   "grad_norm_recurrent",
                                                   "mirror_loss",
                                                   "lr",
                                                   "batch_steps",
                                                   "chunks",
                                                   "env_steps_per_s",
                                                   "update_s",
                                                   "iteration_s",
                                                   "actors_alive",
                                                   "dropped_total",
                                                   "dropped_stale",
                                                   "dropped_malformed",
                                                   "dropped_episode_ends",
                                                   "dropped_depth_frames",
                                                   "mean_policy_lag",
                                                   "depth_frames",
                                                   "vae_loss",
                                                   "vae_anchor",
                                                   "demotions",
                                                   "val_goal_reached",
                                                   "val_iteration",
                                                   "val_best"};
  return columns;
}

std::map<std::string, double> metrics_row(const IterationReport& r) {
  const auto d = [](std::uint64_t v) { return static_cast<double>(v); };
  const std::uint64_t stale = dropped(r, "stale_policy") + dropped(r, "stale_encoder");
  std::map<std::string, double> row = {{"iteration", d(r.iteration)},
                                       {"wall_s", r.wall_s},
                                       {"env_steps", d(r.env_steps)},
                                       {"level", r.level},
                                       {"timeout_rate", r.outcomes.timeout},
                                       {"goal_reached_rate", r.outcomes.goal_reached},
                                       {"collision_rate", r.outcomes.collision},
                                       {"out_of_bounds_rate", r.outcomes.out_of_bounds},
                                       {"mean_return", r.outcomes.mean_return},
                                       {"mean_length", r.outcomes.mean_length},
                                       {"episodes", d(r.episodes)},
                                       {"level_success_rate", r.level_success_rate},
                                       {"level_episodes", d(r.level_episodes)},
                                       {"policy_version", d(r.policy_version)},
                                       {"encoder_version", d(r.encoder_version)},
                                       {"actor_loss", r.ppo.actor_loss},
                                       {"critic_loss", r.ppo.critic_loss},
                                       {"bounds_loss", r.ppo.bounds_loss},
                                       {"entropy", r.ppo.entropy},
                                       {"sigma_forward", r.ppo.sigma[0]},
                                       {"sigma_vertical", r.ppo.sigma[1]},
                                       {"sigma_yaw", r.ppo.sigma[2]},
                                       {"mean_abs_mu_forward", r.ppo.mean_abs_mu[0]},
                                       {"mean_abs_mu_vertical", r.ppo.mean_abs_mu[1]},
                                       {"mean_abs_mu_yaw", r.ppo.mean_abs_mu[2]},
                                       {"kl", r.ppo.kl},
                                       {"kl_first_epoch", r.ppo.kl_first_epoch},
                                       {"kl_behaviour", r.ppo.kl_behaviour},
                                       {"clip_fraction", r.ppo.clip_fraction},
                                       {"grad_norm", r.ppo.grad_norm},
                                       {"grad_norm_recurrent", r.ppo.grad_norm_recurrent},
                                       {"mirror_loss", r.ppo.mirror_loss},
                                       {"lr", r.ppo.lr},
                                       {"batch_steps", d(r.batch_steps)},
                                       {"chunks", d(r.chunks)},
                                       {"env_steps_per_s", r.env_steps_per_s},
                                       {"update_s", r.ppo.update_s},
                                       {"iteration_s", r.iteration_s},
                                       {"actors_alive", d(r.actors_alive)},
                                       {"dropped_total", d(dropped_total(r))},
                                       {"dropped_stale", d(stale)},
                                       {"dropped_malformed", d(dropped_total(r) - stale)},
                                       {"dropped_episode_ends", d(r.dropped_episode_ends)},
                                       {"dropped_depth_frames", d(r.dropped_depth_frames)},
                                       {"mean_policy_lag", r.mean_policy_lag},
                                       {"depth_frames", d(r.depth_frames)},
                                       {"demotions", d(r.demotions)}};
  if (r.vae) {
    row["vae_loss"] = r.vae->total;
    row["vae_anchor"] = r.vae->anchor;
  }
  if (r.validation) {
    row["val_goal_reached"] = r.validation->score;
    row["val_iteration"] = d(r.validation->iteration);
    row["val_best"] = r.validation->best ? 1 : 0;
  }
  return row;
}

std::map<std::string, double> validation_row(const IterationReport& r) {
  static const char* const kKept[] = {
      "iteration",       "wall_s",           "env_steps",     "level",   "policy_version",
      "encoder_version", "val_goal_reached", "val_iteration", "val_best"};
  const std::map<std::string, double> full = metrics_row(r);
  std::map<std::string, double> row;
  for (const char* key : kKept) {
    const auto at = full.find(key);
    if (at != full.end()) row.insert(*at);
  }
  return row;
}

std::string status_line(const IterationReport& r) {
  const OutcomeRates& o = r.outcomes;
  std::ostringstream line;
  line << std::fixed << "it " << r.iteration << " | " << std::setprecision(0)
       << static_cast<double>(r.env_steps) / 1000.0 << "k steps " << r.env_steps_per_s
       << "/s | level " << r.level << " success " << std::setprecision(1)
       << 100 * r.level_success_rate << "% (" << r.level_episodes << " ep) | goal "
       << 100 * o.goal_reached << "% timeout " << 100 * o.timeout << "% coll " << 100 * o.collision
       << "% oob " << 100 * o.out_of_bounds << "% | return " << o.mean_return << " | kl "
       << std::setprecision(4) << r.ppo.kl << " lr " << std::scientific << std::setprecision(1)
       << r.ppo.lr << std::fixed;
  if (r.ppo.mirror_loss > 0) line << " mirror " << std::setprecision(4) << r.ppo.mirror_loss;
  line << " | update " << std::setprecision(0) << 1000 * r.ppo.update_s << " ms | actors "
       << r.actors_alive << " | dropped " << dropped_total(r);
  if (r.time_left_s >= 0) line << " | left " << format_duration(r.time_left_s);
  if (r.other_learners > 0) line << " | other learners on this run " << r.other_learners;
  if (r.vae) {
    line << " | VAE round " << r.vae_rounds << ": loss " << std::setprecision(0) << r.vae->total
         << " anchor " << std::setprecision(3) << r.vae->anchor << " -> encoder v"
         << r.encoder_version;
  }
  return line.str();
}

void write_summary(const std::string& path, const RunSummary& s) {
  const IterationReport& r = s.last;
  JsonObject j;
  j.add("iterations", static_cast<double>(r.iteration));
  j.add("env_steps", static_cast<double>(r.env_steps));
  j.add("wall_s", r.wall_s);
  j.add("level", r.level);
  j.add("goal_reached_rate", r.outcomes.goal_reached);
  j.add("timeout_rate", r.outcomes.timeout);
  j.add("collision_rate", r.outcomes.collision);
  j.add("out_of_bounds_rate", r.outcomes.out_of_bounds);
  j.add("level_success_rate", r.level_success_rate);
  j.add("episodes", static_cast<double>(r.episodes));
  j.add("dropped_chunks", static_cast<double>(dropped_total(r)));
  j.add("dropped_episode_ends", static_cast<double>(r.dropped_episode_ends));
  j.add("dropped_depth_frames", static_cast<double>(r.dropped_depth_frames));
  j.add("other_learners", static_cast<double>(r.other_learners));
  if (s.best_validation >= 0) {
    j.add("best_validation_goal_reached", s.best_validation);
    j.add("best_validation_iteration", static_cast<double>(s.best_validation_iteration));
  }
  for (const auto& [level, at] : s.passed) {
    j.add("level" + std::to_string(level) + "_passed_wall_s", at.wall_s);
    j.add("level" + std::to_string(level) + "_passed_env_steps", at.env_steps);
  }
  if (s.from_log) {
    j.add("log_weights_compared", static_cast<double>(s.log_compared));
    j.add("log_weights_matched", static_cast<double>(s.log_matched));
    j.add("log_first_divergence_iteration", static_cast<double>(s.log_first_divergence));
  }
  j.write(path);
}

}  // namespace navrl::learner
