// metrics.csv: every value the learner reports has a column (the validation score and the
// demotion count were once computed and silently left out), a key without a column is an
// error, and a resumed file keeps its rows.
#include "learner/metrics.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "learner/iteration_report.h"

namespace navrl::learner {
namespace {

namespace fs = std::filesystem;

std::string first_line(const fs::path& p) {
  std::ifstream in(p);
  std::string line;
  std::getline(in, line);
  return line;
}

IterationReport report_with_everything() {
  IterationReport r;
  r.iteration = 400;
  r.env_steps = 819200;
  r.demotions = 2;
  r.vae = VaeLossValues{};
  ValidationResult v;
  v.iteration = 400;
  v.score = 0.703;
  v.level_rates = {0.75, 0.656};
  v.best = true;
  r.validation = v;
  return r;
}

TEST(Metrics, EveryReportedValueHasAColumn) {
  const auto row = metrics_row(report_with_everything());
  const auto& columns = metrics_columns();
  for (const auto& [key, value] : row) {
    EXPECT_NE(std::find(columns.begin(), columns.end(), key), columns.end()) << key;
  }
  for (const char* key : {"val_goal_reached", "val_iteration", "val_best", "demotions"}) {
    EXPECT_EQ(row.count(key), 1u) << key;
  }
}

TEST(Metrics, ValidationIsWrittenAndResumed) {
  const fs::path dir = fs::temp_directory_path() / ("navrl-metrics" + std::to_string(getpid()));
  fs::create_directories(dir);
  const fs::path csv = dir / "metrics.csv";
  {
    MetricsLog log(csv.string(), metrics_columns());
    IterationReport plain;
    plain.iteration = 399;
    log.add(metrics_row(plain));
    log.add(metrics_row(report_with_everything()));
    EXPECT_THROW(log.add({{"iteration", 401}, {"no_such_column", 1}}), std::logic_error);
    EXPECT_EQ(log.rows(), 2u);  // the refused row is not half-written
    log.plot((dir / "training.png").string());
  }
  EXPECT_NE(first_line(csv).find("val_goal_reached"), std::string::npos);
  EXPECT_TRUE(fs::exists(dir / "training.png"));

  const MetricsLog resumed(csv.string(), metrics_columns(), 400);
  ASSERT_EQ(resumed.rows(), 2u);
  const std::vector<double> val = resumed.column("val_goal_reached");
  EXPECT_TRUE(std::isnan(val[0]));
  EXPECT_DOUBLE_EQ(val[1], 0.703);
  EXPECT_DOUBLE_EQ(resumed.column("val_iteration")[1], 400);
  EXPECT_DOUBLE_EQ(resumed.column("demotions")[1], 2);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace navrl::learner
