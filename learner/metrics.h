#pragma once
// The learner's metrics: one CSV row per iteration (metrics.csv in the run directory) and
// PNG training curves drawn from the same rows (plots/training.png). On resume the existing
// rows are read back, so curves and CSV continue where the checkpoint left off.

#include <map>
#include <string>
#include <vector>

namespace navrl::learner {

class MetricsLog {
 public:
  // Opens `csv_path` with `columns`; keeps the rows whose iteration <= keep_up_to (-1: start
  // afresh, truncating the file).
  MetricsLog(std::string csv_path, std::vector<std::string> columns, double keep_up_to = -1);

  // Appends one row; missing columns are written empty (NaN in memory). A key that is not
  // one of the columns throws std::logic_error (it would be lost without a trace).
  void add(const std::map<std::string, double>& row);
  // Redraws the training curves (return, outcome rates, level, losses) into `png_path`.
  void plot(const std::string& png_path) const;
  std::size_t rows() const { return rows_.size(); }
  // The values of one column, in row order.
  std::vector<double> column(const std::string& name) const;

 private:
  std::string path_;
  std::vector<std::string> columns_;
  std::vector<std::vector<double>> rows_;
};

}  // namespace navrl::learner
