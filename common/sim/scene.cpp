#include "sim/scene.h"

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

}  // namespace navrl::sim
