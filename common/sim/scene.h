#pragma once
// The static geometry of a world as one triangle mesh in W: the obstacles of a layout, the
// four enclosure walls and the ground. The same mesh goes to Embree (rendering) and to ODE
// (collision), so what the camera sees is exactly what the drone can hit.

#include "sim/layout.h"
#include "sim/mesh.h"

namespace navrl::sim {

inline constexpr double kWallThicknessM = 0.2;
inline constexpr double kWallExtraHeightM = 1.0;  // walls reach above the height bound

TriangleMesh build_scene_mesh(const WorldLayout& layout);
// The obstacles only (top-down maps, the solvability search), at the layout's
// obstacle_height: under kCeiling each reaches at least layout.height_m.
TriangleMesh build_obstacle_mesh(const WorldLayout& layout);

}  // namespace navrl::sim
