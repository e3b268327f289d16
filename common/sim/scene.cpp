#include "sim/scene.h"

#include <cmath>
#include <limits>

namespace navrl::sim {

TriangleMesh build_obstacle_mesh(const WorldLayout& layout) {
  const double min_top_m =
      layout.obstacle_height == ObstacleHeight::kCeiling ? layout.height_m : 0.0;
  TriangleMesh mesh;
  for (const ObstacleSpec& o : layout.obstacles) mesh.append(o.mesh_W(min_top_m));
  return mesh;
}

TriangleMesh build_obstacle_caps(const WorldLayout& layout, double cap_m) {
  TriangleMesh caps;
  if (cap_m <= 0 || layout.obstacle_height != ObstacleHeight::kCeiling) return caps;
  const auto bottom = static_cast<float>(layout.height_m);
  const auto top = static_cast<float>(layout.height_m + cap_m);
  for (const ObstacleSpec& o : layout.obstacles) {
    const TriangleMesh m_W = o.mesh_W(layout.height_m);
    if (m_W.vertices.empty()) continue;
    // The footprint in the obstacle's frame: W -> O is the inverse yaw about p_WO.
    const Eigen::Matrix3f R_WO = yaw_rotation(o.yaw_rad).toRotationMatrix().cast<float>();
    const Eigen::Vector3f p_WO = o.p_WO.cast<float>();
    Eigen::Vector2f lo = Eigen::Vector2f::Constant(std::numeric_limits<float>::max());
    Eigen::Vector2f hi = -lo;
    for (const Eigen::Vector3f& v_W : m_W.vertices) {
      const Eigen::Vector3f v_O = R_WO.transpose() * (v_W - p_WO);
      lo = lo.cwiseMin(v_O.head<2>());
      hi = hi.cwiseMax(v_O.head<2>());
    }
    const float z0 = bottom - p_WO.z(), z1 = top - p_WO.z();
    caps.append(make_box({lo.x(), lo.y(), z0}, {hi.x(), hi.y(), z1}).transformed(R_WO, p_WO));
  }
  return caps;
}

TriangleMesh build_scene_mesh(const WorldLayout& layout, double cap_m) {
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
  mesh.append(build_obstacle_caps(layout, cap_m));  // last: the mesh below is the uncapped one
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
