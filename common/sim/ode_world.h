#pragma once
// One ODE world per env (DESIGN.md §4): the drone's rigid body with its box collision geom
// (sim/collision_body.h), the static scene as a trimesh, and the RL step as `substeps`
// physics steps of the controller + motor model (rigid_body), the thesis' velocity
// override (kinematic) or an identified closed-loop response (first_order,
// sim/first_order.h: the body is kept upright and its velocities follow the model).
// Single-threaded: Debian's ODE has no thread-local storage, so never step two OdeWorlds
// from two threads at once. RAII over every ODE handle.

#include <deque>
#include <memory>

#include "sim/first_order.h"
#include "sim/mesh.h"
#include "sim/quadrotor.h"

namespace navrl::sim {

enum class DynamicsMode { kRigidBody, kKinematic, kFirstOrder };

struct PhysicsParams {
  DynamicsMode mode = DynamicsMode::kRigidBody;
  FirstOrderParams first_order = rigid_body_first_order();  // kFirstOrder only
  double dt_s = 0.01;  // physics and controller period (100 Hz)
  int substeps = 20;   // per RL step: 20 x 10 ms = 0.2 s (thesis §6.2.1's dt)
  double step_s() const { return dt_s * substeps; }  // one RL step [s]
};

class OdeWorld {
 public:
  OdeWorld(const QuadrotorParams& quad, const ControllerGains& gains);
  ~OdeWorld();
  OdeWorld(const OdeWorld&) = delete;
  OdeWorld& operator=(const OdeWorld&) = delete;

  // Replaces the static geometry (a mesh in W; it is copied).
  void set_scene(const TriangleMesh& scene_W);
  // Puts the drone at rest at the pose, motors at hover thrust (first_order: the response
  // at rest, no command history).
  void reset_drone(const Eigen::Vector3d& p_WB, double yaw_rad);
  void set_state(const BodyState& s);

  // One RL step; true if the drone touched the scene during it.
  bool step(const VelocityCommand& cmd, const PhysicsParams& physics);
  // One physics step with given rotor thrust commands (tests: free fall, open loop).
  bool step_open_loop(const RotorThrusts& command, double dt_s);

  BodyState state() const;
  const RotorThrusts& rotor_thrusts() const { return thrusts_; }

 private:
  bool physics_step(const RotorThrusts& command, double dt_s);
  // Upright body with heading-frame velocity (u, 0, w) and yaw rate r for one physics step.
  bool velocity_override_step(double u, double w, double r, double dt_s);
  bool first_order_step(const VelocityCommand& cmd, const PhysicsParams& physics);
  struct Handles;
  std::unique_ptr<Handles> h_;
  QuadrotorParams quad_;
  ControllerGains gains_;
  RotorThrusts thrusts_{};
  // first_order: time since reset, the response (u, w, r) and the recent commands.
  struct FirstOrderState {
    double t_s = 0;
    double y[3] = {0, 0, 0};
    std::deque<double> time;
    std::deque<double> cmd[3];
  } fo_;
};

}  // namespace navrl::sim
