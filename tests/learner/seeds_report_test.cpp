// seeds.md: a level that most runs did not pass has no median over all runs, and the median
// of those that passed is shown beside it, so one lucky seed cannot pass for the median.
#include "learner/seeds_report.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace navrl::learner {
namespace {

namespace fs = std::filesystem;

// A run's summary.json with the levels it passed at (minutes) and its best validation.
fs::path fake_run(const fs::path& dir, const std::vector<double>& passed_min, double val) {
  fs::create_directories(dir);
  JsonObject j;
  j.add("iterations", 1000).add("env_steps", 2.2e6).add("wall_s", 1980.0);
  j.add("level", static_cast<int>(passed_min.size())).add("level_success_rate", 0.797);
  if (val >= 0) j.add("best_validation_goal_reached", val).add("best_validation_iteration", 400);
  for (std::size_t l = 0; l < passed_min.size(); ++l) {
    j.add("level" + std::to_string(l) + "_passed_wall_s", passed_min[l] * 60);
    j.add("level" + std::to_string(l) + "_passed_env_steps", passed_min[l] * 60e3);
  }
  j.write((dir / "summary.json").string());
  return dir;
}

std::string row_of(const std::string& md, const std::string& start) {
  const auto at = md.find("\n" + start);
  return at == std::string::npos ? "" : md.substr(at + 1, md.find('\n', at + 1) - at - 1);
}

TEST(SeedsReport, MedianOverAllRunsCountsTheRunsThatDidNotPass) {
  const fs::path dir = fs::temp_directory_path() / ("navrl-seeds" + std::to_string(getpid()));
  const std::vector<fs::path> runs = {
      fake_run(dir / "seed-1", {1, 2, 4, 5, 10, 28}, 0.66),  // passed level 5
      fake_run(dir / "seed-2", {1, 2, 4, 5, 6}, 0.70),       // ended at level 5
      fake_run(dir / "seed-3", {2, 3, 5, 6}, -1),            // ended at level 4, no validation
  };
  const SeedsReport r = seeds_report(runs, {1, 2, 3}, LearnerConfig{});

  EXPECT_EQ(row_of(r.markdown, "| 0 |"), "| 0 | 3/3 | 1.0 | 1.0 [1.0, 2.0] | 0.06 [0.06, 0.12] |");
  // Level 4: two of three passed; the median run is the later of the two.
  EXPECT_EQ(row_of(r.markdown, "| 4 |"),
            "| 4 | 2/3 | 10.0 | 8.0 [6.0, 10.0] | 0.48 [0.36, 0.60] |");
  // Level 5: one of three passed; no median over all runs.
  EXPECT_EQ(row_of(r.markdown, "| 5 |"),
            "| 5 | 1/3 | not passed | 28.0 [28.0, 28.0] | 1.68 [1.68, 1.68] |");
  EXPECT_EQ(row_of(r.markdown, "| 6 |"), "| 6 | 0/3 | not passed | - | - |");
  EXPECT_EQ(row_of(r.markdown, "| 2 | 5 |"), "| 2 | 5 | 33.0 | 2.20 | 0.797 | 0.700 (400) |");
  EXPECT_EQ(row_of(r.markdown, "| 3 | 4 |"), "| 3 | 4 | 33.0 | 2.20 | 0.797 | - |");

  const std::string json = r.json.text();
  EXPECT_NE(json.find("\"wall_min_median_all_runs\": null"), std::string::npos) << json;
  EXPECT_NE(json.find("\"wall_min_median_all_runs\": 10"), std::string::npos) << json;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace navrl::learner
