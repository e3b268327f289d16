#include "learner/metrics.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "plot/plot.h"

namespace navrl::learner {

namespace {
std::string header(const std::vector<std::string>& columns) {
  std::string h;
  for (std::size_t i = 0; i < columns.size(); ++i) h += (i ? "," : "") + columns[i];
  return h;
}
}  // namespace

MetricsLog::MetricsLog(std::string csv_path, std::vector<std::string> columns, double keep_up_to)
    : path_(std::move(csv_path)), columns_(std::move(columns)) {
  namespace fs = std::filesystem;
  if (fs::path(path_).has_parent_path()) fs::create_directories(fs::path(path_).parent_path());
  if (keep_up_to >= 0 && fs::exists(path_)) {
    std::ifstream in(path_);
    std::string line;
    std::getline(in, line);
    // Columns are matched by name: a file of an older version (fewer columns) resumes with
    // the new ones empty; a column this version does not write is an error.
    std::vector<std::string> file_columns;
    std::stringstream hs(line);
    for (std::string c; std::getline(hs, c, ',');) file_columns.push_back(c);
    if (file_columns.empty() || file_columns.front() != columns_.front()) {
      throw std::runtime_error("metrics: '" + path_ + "' does not start with the column '" +
                               columns_.front() + "'; move it away to resume");
    }
    std::vector<std::size_t> at(file_columns.size());
    for (std::size_t k = 0; k < file_columns.size(); ++k) {
      const auto it = std::find(columns_.begin(), columns_.end(), file_columns[k]);
      if (it == columns_.end()) {
        throw std::runtime_error("metrics: '" + path_ + "' has the column '" + file_columns[k] +
                                 "', which this version does not write; move it away to resume");
      }
      at[k] = static_cast<std::size_t>(it - columns_.begin());
    }
    while (std::getline(in, line)) {
      std::vector<double> row(columns_.size(), std::numeric_limits<double>::quiet_NaN());
      std::stringstream ls(line);
      std::string cell;
      for (std::size_t k = 0; k < at.size() && std::getline(ls, cell, ','); ++k) {
        if (!cell.empty()) row[at[k]] = std::stod(cell);
      }
      if (row[0] <= keep_up_to) rows_.push_back(std::move(row));
    }
  }
  // Rewrite the kept rows: rows after the checkpoint's iteration are discarded with it.
  std::ofstream out(path_, std::ios::trunc);
  out << header(columns_) << "\n";
  out.precision(9);
  for (const auto& row : rows_) {
    for (std::size_t i = 0; i < row.size(); ++i) {
      if (i) out << ',';
      if (!std::isnan(row[i])) out << row[i];
    }
    out << "\n";
  }
  if (!out) throw std::runtime_error("metrics: cannot write '" + path_ + "'");
}

void MetricsLog::add(const std::map<std::string, double>& values) {
  for (const auto& [key, value] : values) {
    if (std::find(columns_.begin(), columns_.end(), key) == columns_.end()) {
      throw std::logic_error("metrics: '" + key + "' is not a column of '" + path_ +
                             "' (add it to the column list)");
    }
  }
  std::vector<double> row(columns_.size(), std::numeric_limits<double>::quiet_NaN());
  for (std::size_t i = 0; i < columns_.size(); ++i) {
    const auto it = values.find(columns_[i]);
    if (it != values.end()) row[i] = it->second;
  }
  std::ofstream out(path_, std::ios::app);
  out.precision(9);
  for (std::size_t i = 0; i < row.size(); ++i) {
    if (i) out << ',';
    if (!std::isnan(row[i])) out << row[i];
  }
  out << "\n";
  rows_.push_back(std::move(row));
}

std::vector<double> MetricsLog::column(const std::string& name) const {
  std::vector<double> v;
  for (std::size_t i = 0; i < columns_.size(); ++i) {
    if (columns_[i] != name) continue;
    for (const auto& row : rows_) v.push_back(row[i]);
  }
  return v;
}

void MetricsLog::plot(const std::string& png_path) const {
  const std::vector<double> x = column("env_steps");
  auto series = [&](const std::string& col, const std::string& label) {
    plot::Series s{label, {}, {}};
    const std::vector<double> y = column(col);
    for (std::size_t i = 0; i < y.size() && i < x.size(); ++i) {
      if (std::isnan(y[i])) continue;
      s.x.push_back(x[i]);
      s.y.push_back(y[i]);
    }
    return s;
  };
  if (x.empty()) return;
  const cv::Mat ret = plot::line_plot("mean episode return (last episodes)", "env steps",
                                      {series("mean_return", "return")}, 640, 400);
  const cv::Mat outcomes = plot::line_plot(
      "episode ends over the last episodes", "env steps",
      {series("timeout_rate", "timeout"), series("collision_rate", "collision"),
       series("out_of_bounds_rate", "out of bounds"), series("goal_reached_rate", "goal reached"),
       series("val_goal_reached", "validation: goal reached")},
      640, 400);
  const cv::Mat level = plot::line_plot(
      "curriculum", "env steps",
      {series("level", "level"), series("level_success_rate", "success at level")}, 640, 400);
  const cv::Mat losses = plot::line_plot("PPO", "env steps",
                                         {series("actor_loss", "actor loss"),
                                          series("critic_loss", "critic loss"), series("kl", "KL")},
                                         640, 400);
  plot::write_png(png_path, plot::grid({{ret, outcomes}, {level, losses}}));
}

}  // namespace navrl::learner
