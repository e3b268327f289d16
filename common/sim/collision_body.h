#pragma once
// The drone's collision body (DESIGN.md §4): one box in B, centred at the centre of mass and
// aligned with the body axes. ODE collides it with the scene (sim/ode_world.h), the depth
// rule measures the clearance from its surface (sim/task.h), and the solvability search
// inflates obstacles by it (sim/solvability.h), so all three agree on what "the drone" is.
//
// Default: a 0.5 m-class quadrotor. QuadrotorParams puts the rotors on the body diagonals at
// arm_length 0.17 m, i.e. rotor centres at (+-0.120, +-0.120) m in B. 9-inch propellers
// (radius 0.114 m, the largest that do not overlap at that 0.24 m rotor spacing) reach
// +-0.234 m along x and y; 16 mm of prop guard makes the 0.50 m square. The 0.15 m height
// spans the propeller discs, the arms and the battery below the centre of mass.

#include <Eigen/Core>

#include <algorithm>
#include <cmath>

namespace navrl::sim {

struct CollisionBody {
  double length_m = 0.50;  // along x_B (rotor tip to rotor tip, with guards)
  double width_m = 0.50;   // along y_B
  double height_m = 0.15;  // along z_B

  Eigen::Vector3d half_extents_m() const {
    return 0.5 * Eigen::Vector3d(length_m, width_m, height_m);
  }
  // Radius of the vertical cylinder that contains the box at any yaw: the half diagonal of
  // the footprint (0.354 m for the default).
  double horizontal_circumradius_m() const {
    return 0.5 * std::sqrt(length_m * length_m + width_m * width_m);
  }
  // Radius of the vertical cylinder the box contains at any yaw (0.25 m for the default).
  double horizontal_inradius_m() const { return 0.5 * std::min(length_m, width_m); }

  // Euclidean distance from a point given in B to the box (0 inside or on it).
  double distance_m(const Eigen::Vector3d& p_B) const {
    return (p_B.cwiseAbs() - half_extents_m()).cwiseMax(0.0).norm();
  }
};

}  // namespace navrl::sim
