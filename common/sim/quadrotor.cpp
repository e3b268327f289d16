#include "sim/quadrotor.h"

#include <algorithm>
#include <cmath>

namespace navrl::sim {
namespace {

// Rotor positions (x, y) in B and spin signs (+1: drag torque about +z_B).
struct Rotor {
  double x, y, spin;
};

std::array<Rotor, 4> rotors(const QuadrotorParams& p) {
  const double a = p.arm_length_m / std::sqrt(2.0);
  return {{{a, a, +1.0}, {-a, a, -1.0}, {-a, -a, +1.0}, {a, -a, -1.0}}};
}

// Rows: thrust, torque x, torque y, torque z; columns: rotors.
Eigen::Matrix4d allocation_matrix(const QuadrotorParams& p) {
  Eigen::Matrix4d A;
  const auto r = rotors(p);
  for (int i = 0; i < 4; ++i) {
    // Torque of force (0, 0, f) at (x, y, 0): r x F = (y f, -x f, 0).
    A(0, i) = 1.0;
    A(1, i) = r[i].y;
    A(2, i) = -r[i].x;
    A(3, i) = r[i].spin * p.torque_coefficient_m;
  }
  return A;
}

}  // namespace

BodyWrench rotor_wrench(const RotorThrusts& f, const QuadrotorParams& p) {
  const Eigen::Vector4d v = allocation_matrix(p) * Eigen::Vector4d(f[0], f[1], f[2], f[3]);
  return BodyWrench{v(0), v.tail<3>()};
}

RotorThrusts allocate_thrusts(const BodyWrench& w, const QuadrotorParams& p) {
  // The X layout's allocation matrix is invertible; solve once per call (4x4, cheap).
  const Eigen::Vector4d f =
      allocation_matrix(p).inverse() *
      Eigen::Vector4d(w.thrust_n, w.torque_B.x(), w.torque_B.y(), w.torque_B.z());
  RotorThrusts out;
  for (int i = 0; i < 4; ++i) out[i] = std::clamp(f(i), 0.0, p.max_rotor_thrust_n);
  return out;
}

RotorThrusts motor_lag_step(const RotorThrusts& current, const RotorThrusts& command, double dt_s,
                            const QuadrotorParams& p) {
  // Exact discretisation of df/dt = (f_cmd - f) / tau over dt (stable for any dt).
  const double alpha = 1.0 - std::exp(-dt_s / p.motor_time_constant_s);
  RotorThrusts out;
  for (int i = 0; i < 4; ++i) out[i] = current[i] + (command[i] - current[i]) * alpha;
  return out;
}

double heading_of(const Eigen::Quaterniond& q_WB) {
  const Eigen::Vector3d x_B_W = q_WB * Eigen::Vector3d::UnitX();
  return std::atan2(x_B_W.y(), x_B_W.x());
}

RotorThrusts velocity_controller(const BodyState& s, const VelocityCommand& cmd,
                                 const QuadrotorParams& p, const ControllerGains& g) {
  const Eigen::Matrix3d R_WB = s.q_WB.toRotationMatrix();
  const double yaw = heading_of(s.q_WB);
  const Eigen::Matrix3d R_WH = yaw_rotation(yaw).toRotationMatrix();

  // Velocity loop in W: desired velocity from the heading-frame command.
  const Eigen::Vector3d v_d_W = R_WH * Eigen::Vector3d(cmd.u_mps, 0.0, cmd.w_mps);
  Eigen::Vector3d a_d_W = g.k_velocity.cwiseProduct(v_d_W - s.v_WB_W);
  const double a_h = a_d_W.head<2>().norm();
  if (a_h > g.max_acceleration_mps2) a_d_W.head<2>() *= g.max_acceleration_mps2 / a_h;

  // Desired force: m a_d plus gravity and drag feed-forward.
  Eigen::Vector3d F_d_W = p.mass_kg * (a_d_W + Eigen::Vector3d(0, 0, p.gravity_mps2)) +
                          p.linear_drag_ns_per_m * s.v_WB_W;
  F_d_W.z() = std::max(F_d_W.z(), 0.1 * p.mass_kg * p.gravity_mps2);
  // Tilt limit: shrink the horizontal part so the thrust axis stays within max_tilt.
  const double max_h = F_d_W.z() * std::tan(g.max_tilt_rad);
  const double h = F_d_W.head<2>().norm();
  if (h > max_h) F_d_W.head<2>() *= max_h / h;

  // Desired attitude: z_B along F_d, x_B as close to the current heading as possible.
  const Eigen::Vector3d b3 = F_d_W.normalized();
  const Eigen::Vector3d heading(std::cos(yaw), std::sin(yaw), 0.0);
  const Eigen::Vector3d b2 = b3.cross(heading).normalized();
  Eigen::Matrix3d R_WD;
  R_WD.col(0) = b2.cross(b3);
  R_WD.col(1) = b2;
  R_WD.col(2) = b3;

  // Attitude error on SO(3) (Lee et al.): e_R = 1/2 vee(R_d^T R - R^T R_d).
  const Eigen::Matrix3d E = 0.5 * (R_WD.transpose() * R_WB - R_WB.transpose() * R_WD);
  const Eigen::Vector3d e_R(E(2, 1), E(0, 2), E(1, 0));
  Eigen::Vector3d w_d_B = -g.k_attitude.cwiseProduct(e_R);
  w_d_B.z() += cmd.r_radps;  // yaw is rate-commanded: no yaw-angle error exists

  // Rate loop with the gyroscopic term.
  const Eigen::Vector3d J = p.inertia_kgm2;
  const Eigen::Vector3d torque_B = J.cwiseProduct(g.k_rate.cwiseProduct(w_d_B - s.w_WB_B)) +
                                   s.w_WB_B.cross(J.cwiseProduct(s.w_WB_B));

  // Collective thrust: the desired force projected on the current body z axis.
  const double thrust = std::max(0.0, F_d_W.dot(R_WB.col(2)));
  return allocate_thrusts(BodyWrench{thrust, torque_B}, p);
}

}  // namespace navrl::sim
