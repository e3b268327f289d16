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

// cap_m > 0 (sim.obstacle_cap_m): above each obstacle of a kCeiling layout, from the height
// bound up to cap_m higher, a box over the obstacle's footprint (its extent in its own frame,
// rotated by its yaw). The obstacles below the bound are unchanged; what changes is the
// image: without a cap the camera sees open space above every obstacle it looks up at, a
// way over that would end the episode out of bounds. The one change to the task: a cap's
// underside, at the bound, lies within the collision margin of a drone flying in the top
// 0.3 m over the footprint of an obstacle that narrows upwards (pyramid, tree).
TriangleMesh build_scene_mesh(const WorldLayout& layout, double cap_m = 0);
// The caps alone (empty unless cap_m > 0 and the layout is kCeiling).
TriangleMesh build_obstacle_caps(const WorldLayout& layout, double cap_m);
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
