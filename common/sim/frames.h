#pragma once
// Frames and the rigid-body state shared by the simulation (STYLE.md §1).
//   W  world: origin at the enclosure centre on the ground, z up; the enclosure spans
//      x in [-X/2, X/2], y in [-Y/2, Y/2], z in [0, height].
//   B  body: origin at the drone's centre of mass, x forward, y left, z up.
//   C  camera: origin at the camera, x forward (optical axis), y left, z up (a body-aligned
//      convention: image columns run from +y_C (left) to -y_C, rows from +z_C (top) down).
//   G  goal: origin at the goal, axes parallel to W (the thesis' stationary goal frame).
//   O  obstacle: origin at the obstacle's footprint centre on the ground, z up.
// Names carry frames: p_WB is B's position in W; v_WB_W its velocity expressed in W;
// R_WB rotates B-vectors into W.

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace navrl::sim {

struct BodyState {
  Eigen::Vector3d p_WB = Eigen::Vector3d::Zero();  // [m]
  Eigen::Quaterniond q_WB = Eigen::Quaterniond::Identity();
  Eigen::Vector3d v_WB_W = Eigen::Vector3d::Zero();  // [m/s]
  Eigen::Vector3d w_WB_B = Eigen::Vector3d::Zero();  // body rates [rad/s]
};

// Rotation about world z by `yaw` [rad].
inline Eigen::Quaterniond yaw_rotation(double yaw_rad) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()));
}

}  // namespace navrl::sim
