#include "learner/seeds_report.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

namespace navrl::learner {
namespace {

constexpr double kNotPassed = std::numeric_limits<double>::infinity();

// The median of `v`, where kNotPassed sorts last; kNotPassed when it lands on one.
double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string fixed(double v, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

}  // namespace

SeedsReport seeds_report(const std::vector<std::filesystem::path>& runs,
                         const std::vector<std::int64_t>& seeds, const LearnerConfig& learner) {
  SeedsReport out;
  std::ostringstream md;
  md << "# navrl train over " << runs.size() << " seeds\n\n"
     << "Wall clock and env steps at which each curriculum level passed its promotion rule ("
     << learner.promote_metric << " >= " << learner.promote_threshold << " over "
     << learner.promote_window << " episodes). \"all runs\" is the median over every run, a run "
     << "that did not pass the level counting as later than any that did (so it exists only "
     << "when more than half passed); \"passed\" is the median [min, max] over the runs that "
     << "passed it.\n\n"
     << "| level | passed | wall clock, all runs [min] | wall clock, passed [min] | env steps, "
        "passed [M] |\n|---|---:|---:|---:|---:|\n";
  for (int level = 0; level <= 7; ++level) {
    std::vector<double> all_wall, wall, steps;
    for (const auto& r : runs) {
      const std::string summary = (r / "summary.json").string();
      const std::string key = "level" + std::to_string(level) + "_passed_";
      const auto w = read_json_number(summary, {key + "wall_s"});
      const auto e = read_json_number(summary, {key + "env_steps"});
      all_wall.push_back(w && e ? *w / 60 : kNotPassed);
      if (w && e) {
        wall.push_back(*w / 60);
        steps.push_back(*e / 1e6);
      }
    }
    JsonObject j;
    j.add("runs", static_cast<int>(runs.size())).add("passed", static_cast<int>(wall.size()));
    md << "| " << level << " | " << wall.size() << "/" << runs.size() << " | ";
    const double all = runs.empty() ? kNotPassed : median(all_wall);
    // null in JSON: the median run did not pass.
    j.add("wall_min_median_all_runs", std::isinf(all) ? std::nan("") : all);
    md << (std::isinf(all) ? std::string("not passed") : fixed(all, 1)) << " | ";
    if (!wall.empty()) {
      const auto [w_lo, w_hi] = std::minmax_element(wall.begin(), wall.end());
      const auto [e_lo, e_hi] = std::minmax_element(steps.begin(), steps.end());
      j.add("wall_min_median", median(wall)).add("wall_min_min", *w_lo).add("wall_min_max", *w_hi);
      j.add("env_steps_m_median", median(steps))
          .add("env_steps_m_min", *e_lo)
          .add("env_steps_m_max", *e_hi);
      md << fixed(median(wall), 1) << " [" << fixed(*w_lo, 1) << ", " << fixed(*w_hi, 1) << "] | "
         << fixed(median(steps), 2) << " [" << fixed(*e_lo, 2) << ", " << fixed(*e_hi, 2)
         << "] |\n";
    } else {
      md << "- | - |\n";
    }
    out.json.add("level" + std::to_string(level), std::move(j));
  }

  md << "\n| seed | ended at level | wall clock [min] | env steps [M] | success at the level | "
        "best validation (iteration) |\n|---|---:|---:|---:|---:|---:|\n";
  std::vector<JsonObject> per_run;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const std::string summary = (runs[i] / "summary.json").string();
    const auto num = [&](const char* key) { return read_json_number(summary, {key}); };
    const auto show = [](const std::optional<double>& v, double scale, int digits) {
      return v ? fixed(*v * scale, digits) : std::string("-");
    };
    const auto level = num("level"), wall = num("wall_s"), steps = num("env_steps");
    const auto success = num("level_success_rate");
    const auto val = num("best_validation_goal_reached");
    const auto val_it = num("best_validation_iteration");
    md << "| " << (i < seeds.size() ? std::to_string(seeds[i]) : "?") << " | " << show(level, 1, 0)
       << " | " << show(wall, 1.0 / 60, 1) << " | " << show(steps, 1e-6, 2) << " | "
       << show(success, 1, 3) << " | "
       << (val ? fixed(*val, 3) + " (" + show(val_it, 1, 0) + ")" : std::string("-")) << " |\n";
    JsonObject j;
    j.add("seed", i < seeds.size() ? static_cast<double>(seeds[i]) : std::nan(""));
    const auto put = [&](const char* key, const std::optional<double>& v) {
      j.add(key, v ? *v : std::nan(""));
    };
    put("level", level);
    put("wall_s", wall);
    put("env_steps", steps);
    put("level_success_rate", success);
    put("best_validation_goal_reached", val);
    put("best_validation_iteration", val_it);
    per_run.push_back(std::move(j));
  }
  out.json.add("runs", std::move(per_run));
  out.markdown = md.str();
  return out;
}

}  // namespace navrl::learner
