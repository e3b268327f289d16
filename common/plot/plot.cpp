#include "plot/plot.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace navrl::plot {
namespace {

const cv::Scalar kColours[] = {{180, 100, 30}, {40, 120, 230}, {60, 160, 60},
                               {40, 40, 200},  {150, 80, 150}, {30, 160, 180}};

std::string tick_label(double v) {
  std::ostringstream os;
  os.precision(3);
  os << v;
  return os.str();
}

}  // namespace

cv::Mat line_plot(const std::string& title, const std::string& x_label,
                  const std::vector<Series>& series, int width, int height, bool log_y) {
  cv::Mat img(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  const int left = 80, right = 20, top = 40, bottom = 50;
  const int pw = width - left - right, ph = height - top - bottom;
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  auto ty = [&](double y) { return log_y ? std::log10(std::max(y, 1e-12)) : y; };
  for (const Series& s : series) {
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.y[i])) continue;
      x0 = std::min(x0, s.x[i]);
      x1 = std::max(x1, s.x[i]);
      y0 = std::min(y0, ty(s.y[i]));
      y1 = std::max(y1, ty(s.y[i]));
    }
  }
  if (!(x1 > x0)) x1 = x0 + 1, x0 = std::isfinite(x0) ? x0 : 0, x1 = x0 + 1;
  if (!(y1 > y0)) {
    y0 = std::isfinite(y0) ? y0 - 0.5 : 0;
    y1 = y0 + 1;
  }
  const double pad = 0.05 * (y1 - y0);
  y0 -= pad;
  y1 += pad;
  auto px = [&](double x, double y) {
    return cv::Point(left + static_cast<int>((x - x0) / (x1 - x0) * pw),
                     top + ph - static_cast<int>((ty(y) - y0) / (y1 - y0) * ph));
  };
  const cv::Scalar axis(60, 60, 60), gridc(225, 225, 225);
  for (int k = 0; k <= 5; ++k) {
    const int yy = top + ph - k * ph / 5, xx = left + k * pw / 5;
    cv::line(img, {left, yy}, {left + pw, yy}, gridc, 1);
    cv::line(img, {xx, top}, {xx, top + ph}, gridc, 1);
    const double yv = y0 + k * (y1 - y0) / 5, xv = x0 + k * (x1 - x0) / 5;
    cv::putText(img, tick_label(log_y ? std::pow(10.0, yv) : yv), {5, yy + 4},
                cv::FONT_HERSHEY_SIMPLEX, 0.4, axis, 1, cv::LINE_AA);
    cv::putText(img, tick_label(xv), {xx - 10, top + ph + 18}, cv::FONT_HERSHEY_SIMPLEX, 0.4, axis,
                1, cv::LINE_AA);
  }
  cv::rectangle(img, {left, top}, {left + pw, top + ph}, axis, 1);
  cv::putText(img, title, {left, 25}, cv::FONT_HERSHEY_SIMPLEX, 0.6, axis, 1, cv::LINE_AA);
  cv::putText(img, x_label, {left + pw / 2 - 30, height - 12}, cv::FONT_HERSHEY_SIMPLEX, 0.45, axis,
              1, cv::LINE_AA);
  for (std::size_t k = 0; k < series.size(); ++k) {
    const Series& s = series[k];
    const cv::Scalar c = kColours[k % 6];
    std::vector<cv::Point> pts;
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (std::isfinite(s.y[i])) pts.push_back(px(s.x[i], s.y[i]));
    }
    if (pts.size() == 1) cv::circle(img, pts[0], 3, c, cv::FILLED);
    if (pts.size() > 1) cv::polylines(img, pts, false, c, 2, cv::LINE_AA);
    const int ly = top + 18 + 18 * static_cast<int>(k);
    cv::line(img, {left + pw - 150, ly - 4}, {left + pw - 125, ly - 4}, c, 2);
    cv::putText(img, s.label, {left + pw - 118, ly}, cv::FONT_HERSHEY_SIMPLEX, 0.45, axis, 1,
                cv::LINE_AA);
  }
  return img;
}

cv::Mat colorize_depth(const float* depth, int width, int height) {
  const cv::Mat d(height, width, CV_32F, const_cast<float*>(depth));
  cv::Mat u8;
  d.convertTo(u8, CV_8U, 255.0);
  const cv::Mat inverted = 255 - u8;  // near = high = red in the turbo map
  cv::Mat colour;
  cv::applyColorMap(inverted, colour, cv::COLORMAP_TURBO);
  return colour;
}

cv::Mat grid(const std::vector<std::vector<cv::Mat>>& rows,
             const std::vector<std::string>& row_labels, int gap) {
  if (rows.empty() || rows[0].empty()) return cv::Mat();
  const int cw = rows[0][0].cols, ch = rows[0][0].rows;
  const int label_w = row_labels.empty() ? 0 : 110;
  std::size_t cols = 0;
  for (const auto& r : rows) cols = std::max(cols, r.size());
  cv::Mat out(static_cast<int>(rows.size()) * (ch + gap) + gap,
              label_w + static_cast<int>(cols) * (cw + gap) + gap, CV_8UC3,
              cv::Scalar(255, 255, 255));
  for (std::size_t r = 0; r < rows.size(); ++r) {
    const int y = gap + static_cast<int>(r) * (ch + gap);
    if (r < row_labels.size()) {
      cv::putText(out, row_labels[r], {5, y + ch / 2}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
                  cv::Scalar(40, 40, 40), 1, cv::LINE_AA);
    }
    for (std::size_t c = 0; c < rows[r].size(); ++c) {
      cv::Mat cell = rows[r][c];
      if (cell.cols != cw || cell.rows != ch)
        cv::resize(cell, cell, {cw, ch}, 0, 0, cv::INTER_NEAREST);
      cell.copyTo(out(cv::Rect(label_w + gap + static_cast<int>(c) * (cw + gap), y, cw, ch)));
    }
  }
  return out;
}

void write_png(const std::string& path, const cv::Mat& image) {
  const std::filesystem::path p(path);
  if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path());
  if (image.empty() || !cv::imwrite(path, image)) {
    throw std::runtime_error("cannot write PNG '" + path + "'");
  }
}

}  // namespace navrl::plot
