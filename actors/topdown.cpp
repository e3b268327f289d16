#include "actors/topdown.h"

#include <opencv2/imgproc.hpp>

#include "sim/scene.h"

namespace navrl::actors {
namespace {

const cv::Scalar kWall(60, 60, 60), kObstacle(90, 120, 150), kSpawn(40, 170, 40),
    kGoal(40, 40, 220), kBackground(245, 245, 245);

cv::Scalar outcome_colour(sim::Outcome o) {
  switch (o) {
    case sim::Outcome::kTimeout:
      return {60, 160, 60};  // green: the thesis' success
    case sim::Outcome::kCollision:
      return {40, 40, 210};  // red
    case sim::Outcome::kOutOfBounds:
      return {200, 120, 30};  // blue
    case sim::Outcome::kNone:
      break;
  }
  return {120, 120, 120};
}
}  // namespace

cv::Mat draw_topdown(const sim::WorldLayout& layout, double px_per_m,
                     const std::vector<TopdownTrajectory>& trajectories) {
  const double margin_m = 0.5;
  const int w = static_cast<int>((layout.size_x_m + 2 * margin_m) * px_per_m);
  const int h = static_cast<int>((layout.size_y_m + 2 * margin_m) * px_per_m);
  cv::Mat img(h, w, CV_8UC3, kBackground);
  auto px = [&](double x, double y) {
    return cv::Point(static_cast<int>((x + layout.size_x_m / 2 + margin_m) * px_per_m),
                     static_cast<int>((layout.size_y_m / 2 + margin_m - y) * px_per_m));
  };
  cv::rectangle(img, px(-layout.size_x_m / 2, layout.size_y_m / 2),
                px(layout.size_x_m / 2, -layout.size_y_m / 2), kWall, 3);
  // The obstacle band, where the curriculum places obstacles (6 m free at each end).
  const double band = layout.size_x_m / 2 - 6.0;
  if (band > 0) {
    cv::rectangle(img, px(-band, layout.size_y_m / 2), px(band, -layout.size_y_m / 2),
                  cv::Scalar(225, 225, 225), cv::FILLED);
    cv::rectangle(img, px(-layout.size_x_m / 2, layout.size_y_m / 2),
                  px(layout.size_x_m / 2, -layout.size_y_m / 2), kWall, 3);
  }
  // Footprints: every triangle of every obstacle projected on the ground, filled.
  const sim::TriangleMesh obstacles = sim::build_obstacle_mesh(layout);
  for (const Eigen::Vector3i& t : obstacles.triangles) {
    cv::Point pts[3];
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3f& v = obstacles.vertices[static_cast<std::size_t>(t[k])];
      pts[k] = px(v.x(), v.y());
    }
    cv::fillConvexPoly(img, pts, 3, kObstacle, cv::LINE_AA);
  }
  for (const TopdownTrajectory& tr : trajectories) {
    for (std::size_t i = 1; i < tr.p_W.size(); ++i) {
      cv::line(img, px(tr.p_W[i - 1].x(), tr.p_W[i - 1].y()), px(tr.p_W[i].x(), tr.p_W[i].y()),
               outcome_colour(tr.outcome), 1, cv::LINE_AA);
    }
  }
  const cv::Point spawn = px(layout.p_WB_spawn.x(), layout.p_WB_spawn.y());
  cv::circle(img, spawn, static_cast<int>(0.25 * px_per_m), kSpawn, cv::FILLED, cv::LINE_AA);
  const cv::Point heading = px(layout.p_WB_spawn.x() + 0.8 * std::cos(layout.spawn_yaw_rad),
                               layout.p_WB_spawn.y() + 0.8 * std::sin(layout.spawn_yaw_rad));
  cv::arrowedLine(img, spawn, heading, kSpawn, 2, cv::LINE_AA, 0, 0.3);
  const cv::Point goal = px(layout.p_WG.x(), layout.p_WG.y());
  cv::drawMarker(img, goal, kGoal, cv::MARKER_STAR, static_cast<int>(0.6 * px_per_m), 2);
  return img;
}

}  // namespace navrl::actors
