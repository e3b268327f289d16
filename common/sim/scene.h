#pragma once
// The static geometry of a world as one triangle mesh in W: the obstacles of a layout, the
// four enclosure walls and the ground. The same mesh goes to Embree (rendering) and to ODE
// (collision), so what the camera sees is exactly what the drone can hit.

#include <string>

#include "sim/layout.h"
#include "sim/mesh.h"

namespace navrl::sim {

inline constexpr double kWallThicknessM = 0.2;
inline constexpr double kWallExtraHeightM = 1.0;  // walls reach above the height bound

TriangleMesh build_scene_mesh(const WorldLayout& layout);
// The obstacles only (top-down maps, the solvability search), at the layout's
// obstacle_height: under kCeiling each reaches at least layout.height_m.
TriangleMesh build_obstacle_mesh(const WorldLayout& layout);

// What a point of the world is nearest to among the surfaces of build_scene_mesh: one of the
// layout's obstacles (at its obstacle_height), an enclosure wall or the ground. After a
// collision, what the body hit.
struct NearestSurface {
  int obstacle = -1;  // index into layout.obstacles; -1: a wall or the ground
  std::string what;   // the obstacle's asset name (asset_name), "wall" or "ground"
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();  // the nearest surface point
  double distance_m = 0;
};
NearestSurface nearest_surface(const WorldLayout& layout, const Eigen::Vector3d& p_W);

}  // namespace navrl::sim
