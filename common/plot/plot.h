#pragma once
// PNG pictures for people (DESIGN.md §9): line plots of training curves, colour-mapped
// depth images and image grids. OpenCV's core types only; callers write with write_png.

#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace navrl::plot {

struct Series {
  std::string label;
  std::vector<double> x, y;
};

// A line plot with axes, ticks, a title and a legend; BGR, `width` x `height` pixels.
cv::Mat line_plot(const std::string& title, const std::string& x_label,
                  const std::vector<Series>& series, int width = 800, int height = 480,
                  bool log_y = false);
// Normalised depth (0 near .. 1 far/no return) as BGR with the turbo map (near = red).
cv::Mat colorize_depth(const float* depth, int width, int height);
// Tiles equally sized BGR images row by row, with an optional label at the left of each row.
cv::Mat grid(const std::vector<std::vector<cv::Mat>>& rows,
             const std::vector<std::string>& row_labels = {}, int gap = 4);
// Writes a PNG, creating the directory; throws std::runtime_error on failure.
void write_png(const std::string& path, const cv::Mat& image);

}  // namespace navrl::plot
