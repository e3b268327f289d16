#pragma once
// Pictures of worlds for people: a top-down map (walls, obstacles, spawn, goal, optional
// trajectories coloured by outcome, like thesis figures 7.8-7.19) and a colour-mapped depth
// image. OpenCV stays inside actors/ (and out of widely included headers).

#include <opencv2/core.hpp>
#include <vector>

#include "sim/layout.h"
#include "sim/task.h"

namespace navrl::actors {

struct TopdownTrajectory {
  std::vector<Eigen::Vector3f> p_W;
  sim::Outcome outcome = sim::Outcome::kNone;
};

// BGR image, x_W to the right, y_W up; `px_per_m` pixels per metre.
cv::Mat draw_topdown(const sim::WorldLayout& layout, double px_per_m = 40.0,
                     const std::vector<TopdownTrajectory>& trajectories = {});

}  // namespace navrl::actors
