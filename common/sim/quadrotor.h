#pragma once
// Quadrotor model and cascaded controller (DESIGN.md §4), pure computation in Eigen with no
// physics engine inside (PX4 PositionControl style): the ODE world (sim/ode_world.h) asks
// the controller for rotor thrusts, lags them through the motor model and applies the
// resulting wrench to its rigid body.
//
// Cascade, run at the physics rate (>= 100 Hz) inside each 0.2 s RL step:
//   velocity command (u_d, w_d in the heading frame, yaw rate r_d)
//     -> desired acceleration (P on velocity error, gravity and drag feed-forward)
//     -> desired thrust vector -> desired attitude (tilt-limited, current heading kept)
//     -> body-rate command (P on the SO(3) attitude error, r_d feed-forward on yaw)
//     -> body torques (P on rate error + gyroscopic term)
//     -> rotor thrusts (X-configuration allocation, saturated to [0, max_rotor_thrust]).
// The heading frame H is W rotated by the body yaw, so u_d is horizontal forward speed and
// w_d vertical speed whatever the tilt (the drone has no lateral command; it turns to steer).

#include <array>

#include "sim/collision_body.h"
#include "sim/frames.h"
#include "sim/task.h"

namespace navrl::sim {

// A ~1 kg quadrotor (thesis' RMF-class platform); every value with its unit.
struct QuadrotorParams {
  double mass_kg = 1.0;
  Eigen::Vector3d inertia_kgm2 = Eigen::Vector3d(0.010, 0.010, 0.018);  // diagonal, body axes
  double arm_length_m = 0.17;           // centre to rotor; rotors on the body diagonals (X)
  double max_rotor_thrust_n = 6.0;      // per rotor: thrust-to-weight 2.45
  double motor_time_constant_s = 0.03;  // first-order lag of rotor thrust
  double torque_coefficient_m = 0.016;  // rotor drag torque [N m] per N of thrust (yaw)
  double linear_drag_ns_per_m = 0.10;   // isotropic linear drag [N / (m/s)]
  CollisionBody body;                   // box used for contacts (sim/collision_body.h)
  double gravity_mps2 = 9.81;

  double hover_rotor_thrust_n() const { return mass_kg * gravity_mps2 / 4.0; }
};

// Controller gains and limits; defaults give a forward-velocity step 0 -> 1.5 m/s that
// reaches 90% in ~0.7 s with a few percent overshoot (tests/common/sim/quadrotor_test.cpp).
// The step is 1.5 times the action limit u_max = 1 m/s (ActionScale, sim/task.h), so the
// commands a policy can give stay well inside the tested range.
struct ControllerGains {
  Eigen::Vector3d k_velocity = Eigen::Vector3d(3.5, 3.5, 4.0);  // [1/s]
  Eigen::Vector3d k_attitude = Eigen::Vector3d(9.0, 9.0, 4.0);  // [1/s]
  Eigen::Vector3d k_rate = Eigen::Vector3d(25.0, 25.0, 12.0);   // [1/s]
  double max_tilt_rad = 0.6;                                    // ~34 deg
  double max_acceleration_mps2 = 8.0;                           // horizontal
};

// Rotors: 0 front-left, 1 rear-left, 2 rear-right, 3 front-right (x forward, y left);
// 0 and 2 spin clockwise seen from above (drag torque +z), 1 and 3 counter-clockwise.
using RotorThrusts = std::array<double, 4>;  // [N]

struct BodyWrench {
  double thrust_n = 0;                                 // along +z_B
  Eigen::Vector3d torque_B = Eigen::Vector3d::Zero();  // [N m]
};

// Rotor thrusts -> collective thrust and body torques (X layout, drag torque for yaw).
BodyWrench rotor_wrench(const RotorThrusts& f, const QuadrotorParams& p);
// Inverse of rotor_wrench, each rotor clipped to [0, max_rotor_thrust_n].
RotorThrusts allocate_thrusts(const BodyWrench& w, const QuadrotorParams& p);
// One motor-lag step of length dt: f += (f_cmd - f) (1 - exp(-dt / tau)).
RotorThrusts motor_lag_step(const RotorThrusts& current, const RotorThrusts& command, double dt_s,
                            const QuadrotorParams& p);

// The cascade, stateless: the same inputs give the same thrusts.
RotorThrusts velocity_controller(const BodyState& s, const VelocityCommand& cmd,
                                 const QuadrotorParams& p, const ControllerGains& g);

// Yaw of the body x axis projected on the ground [rad].
double heading_of(const Eigen::Quaterniond& q_WB);

}  // namespace navrl::sim
