#pragma once
// Validation during training (thesis §7.1 picked its best model by iteration, here by a
// held-out score): every learner.validate_every iterations the current policy, with the VAE
// it was trained with, flies learner.validate_episodes episodes in random worlds of each of
// learner.validate_levels, drawn from learner.validate_seed (never a training seed),
// deterministically (policy mean, mu latent), in a `navrl eval` child process at a lower
// priority, so neither actors nor learner wait for it. The score is the mean goal-reached
// rate over those levels; it goes to metrics.csv, and the best policy so far is
// checkpoints/best.ckpt (a policy file, nets/policy_file.h). One round runs at a time.
//
// Validation flies the run's worlds: a run with obstacle caps (sim.obstacle_cap_m > 0) is
// validated on capped worlds, and one that has them in only part of its episodes
// (sim.obstacle_cap_fraction < 1) on both, one `navrl eval` pass after the other; the score
// is then the mean over the levels of both passes, so best.ckpt cannot trade one world for
// the other. With walls in part of the curriculum worlds (sim.wall_fraction > 0) every pass
// draws them in the same share of its worlds.
//
// Files: <run>/validation/candidate.ckpt (the policy being validated), it<N>.json (eval's
// results of worlds without caps, keyed by levelN), it<N>_cap<M>.json (with M m caps),
// eval.log, round/ and round_cap<M>/ (eval's reports of the last round).

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "config/config.h"
#include "nets/policy_file.h"
#include "util/subprocess.h"

namespace navrl::learner {

struct ValidationResult {
  std::uint64_t iteration = 0;      // of the validated policy
  double score = 0;                 // mean goal-reached rate over the levels
  std::vector<double> level_rates;  // per pass (Validator::caps()), then per level
  bool best = false;                // it became checkpoints/best.ckpt
  double seconds = 0;
};

class Validator {
 public:
  Validator(const Config& cfg, std::filesystem::path run_dir);
  ~Validator();  // stops a running round

  bool enabled() const { return every_ > 0; }
  // A round is due after this iteration and none is running. A round that falls due while
  // the previous one still runs is skipped and logged on stderr with the count so far: raise
  // learner.validate_every or lower learner.validate_episodes if that happens often.
  bool due(std::uint64_t iteration);
  // Writes the candidate and starts the child. Throws std::runtime_error if it cannot.
  void start(std::uint64_t iteration, const nets::PolicyFile& candidate);
  // A finished round's result (once), else nullopt. A round whose child failed is reported
  // on stderr and yields no result.
  std::optional<ValidationResult> poll();
  // A round is running (its child has not been polled as finished), and of which iteration.
  bool running() const { return child_ != nullptr; }
  std::uint64_t running_iteration() const { return running_iteration_; }

  // The obstacle cap of each pass of a round ([m], 0: none), from the run's sim config.
  const std::vector<double>& caps() const { return caps_; }

  double best_score() const { return best_score_; }
  std::uint64_t best_iteration() const { return best_iteration_; }
  void restore(double best_score, std::uint64_t best_iteration) {
    best_score_ = best_score;
    best_iteration_ = best_iteration;
  }

 private:
  std::filesystem::path dir_, best_path_;
  int every_, episodes_, nice_;
  std::vector<int> levels_;
  std::vector<double> caps_;
  std::int64_t seed_;
  double wall_fraction_;    // sim.wall_fraction, passed on to each pass
  double wall_to_side_m_;   // sim.wall_opening_to_side_m, likewise
  double wall_off_line_m_;  // sim.wall_opening_off_line_m, likewise
  std::unique_ptr<ChildProcess> child_;
  std::uint64_t running_iteration_ = 0;
  std::size_t pass_ = 0;            // index into caps_ of the running pass
  std::vector<double> pass_rates_;  // the finished passes' rates of the running round
  void start_pass();
  std::string json_of(std::uint64_t iteration, std::size_t pass) const;
  std::chrono::steady_clock::time_point started_;
  double best_score_ = -1;
  std::uint64_t best_iteration_ = 0;
  std::uint64_t skipped_ = 0;
};

}  // namespace navrl::learner
