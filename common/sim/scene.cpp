#include "sim/scene.h"

#include <cmath>

namespace navrl::sim {

TriangleMesh build_obstacle_mesh(const WorldLayout& layout) {
  const double min_top_m =
      layout.obstacle_height == ObstacleHeight::kCeiling ? layout.height_m : 0.0;
  TriangleMesh mesh;
  for (const ObstacleSpec& o : layout.obstacles) mesh.append(o.mesh_W(min_top_m));
  return mesh;
}

TriangleMesh build_scene_mesh(const WorldLayout& layout) {
  TriangleMesh mesh = build_obstacle_mesh(layout);
  const float hx = static_cast<float>(layout.size_x_m / 2);
  const float hy = static_cast<float>(layout.size_y_m / 2);
  const float t = static_cast<float>(kWallThicknessM);
  const float top = static_cast<float>(layout.height_m + kWallExtraHeightM);
  // Walls stand just outside the enclosure so its inside is exactly X x Y.
  mesh.append(make_box({-hx - t, -hy - t, 0}, {-hx, hy + t, top}));  // x = -X/2
  mesh.append(make_box({hx, -hy - t, 0}, {hx + t, hy + t, top}));    // x = +X/2
  mesh.append(make_box({-hx, -hy - t, 0}, {hx, -hy, top}));          // y = -Y/2
  mesh.append(make_box({-hx, hy, 0}, {hx, hy + t, top}));            // y = +Y/2
  // Ground: a thin slab whose top face is z = 0.
  mesh.append(make_box({-hx - t, -hy - t, -t}, {hx + t, hy + t, 0}));
  return mesh;
}

NearestSurface nearest_surface(const WorldLayout& layout, const Eigen::Vector3d& p_W) {
  // The walls' inner faces and the ground's top face are planes (the enclosure's inside is
  // exactly X x Y, scene mesh above); a point inside sees them along the axes.
  const double hx = layout.size_x_m / 2, hy = layout.size_y_m / 2;
  NearestSurface best;
  best.what = "ground";
  best.p_W = Eigen::Vector3d(p_W.x(), p_W.y(), 0.0);
  best.distance_m = std::abs(p_W.z());
  auto wall = [&](const Eigen::Vector3d& q) {
    const double d = (q - p_W).norm();
    if (d < best.distance_m) best = NearestSurface{-1, "wall", q, d};
  };
  wall({std::copysign(hx, p_W.x()), p_W.y(), p_W.z()});
  wall({p_W.x(), std::copysign(hy, p_W.y()), p_W.z()});
  const double min_top_m =
      layout.obstacle_height == ObstacleHeight::kCeiling ? layout.height_m : 0.0;
  for (std::size_t i = 0; i < layout.obstacles.size(); ++i) {
    const ObstacleSpec& o = layout.obstacles[i];
    const ClosestPoint c = closest_point_on_mesh(o.mesh_W(min_top_m), p_W);
    if (c.distance_m < best.distance_m) {
      best = NearestSurface{static_cast<int>(i), asset_name(o.type), c.p, c.distance_m};
    }
  }
  return best;
}

}  // namespace navrl::sim
