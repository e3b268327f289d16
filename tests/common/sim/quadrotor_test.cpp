// Quadrotor model, controller and ODE world against closed-form references.
#include "sim/quadrotor.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "sim/ode_world.h"

namespace navrl::sim {
namespace {

constexpr double kDt = 0.01;  // 100 Hz control and physics

struct StepResponse {
  std::vector<double> t, value;
  double max_value = -1e9;
  Eigen::Vector3d p_start, p_end;
  double max_altitude_change = 0;
  double time_to(double level) const {
    for (std::size_t i = 0; i < value.size(); ++i) {
      if (value[i] >= level) return t[i];
    }
    return 1e9;
  }
};

// Runs the rigid-body world for `seconds` with a constant command from hover at z=1.5 m
// and records `measure(state)` every 10 ms.
template <class Measure>
StepResponse run(const VelocityCommand& cmd, double seconds, Measure measure) {
  OdeWorld world(QuadrotorParams{}, ControllerGains{});
  world.reset_drone(Eigen::Vector3d(0, 0, 1.5), 0.0);
  PhysicsParams physics;
  physics.substeps = 1;
  StepResponse r;
  r.p_start = world.state().p_WB;
  for (int i = 1; i * kDt <= seconds + 1e-9; ++i) {
    world.step(cmd, physics);
    const BodyState s = world.state();
    r.t.push_back(i * kDt);
    r.value.push_back(measure(s));
    r.max_value = std::max(r.max_value, r.value.back());
    r.max_altitude_change = std::max(r.max_altitude_change, std::abs(s.p_WB.z() - r.p_start.z()));
  }
  r.p_end = world.state().p_WB;
  return r;
}

TEST(Quadrotor, AllocationInvertsTheWrench) {
  const QuadrotorParams p;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> f(0.5, 5.5);
  for (int k = 0; k < 100; ++k) {
    const RotorThrusts thrusts = {f(rng), f(rng), f(rng), f(rng)};
    const BodyWrench w = rotor_wrench(thrusts, p);
    const RotorThrusts back = allocate_thrusts(w, p);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(back[i], thrusts[i], 1e-9);
  }
}

TEST(Quadrotor, RotorLayoutGivesExpectedTorqueSigns) {
  const QuadrotorParams p;
  // More thrust on the left rotors (0, 1) rolls right-side down: +x torque.
  EXPECT_GT(rotor_wrench({3, 3, 2, 2}, p).torque_B.x(), 0);
  // More thrust on the front rotors (0, 3) pitches nose up: -y torque.
  EXPECT_LT(rotor_wrench({3, 2, 2, 3}, p).torque_B.y(), 0);
  // Rotors 0 and 2 make +z drag torque.
  EXPECT_GT(rotor_wrench({3, 2, 3, 2}, p).torque_B.z(), 0);
}

TEST(Quadrotor, AllocationSaturatesEachRotor) {
  const QuadrotorParams p;
  const RotorThrusts f = allocate_thrusts(BodyWrench{100.0, Eigen::Vector3d(5, 0, 0)}, p);
  for (double x : f) {
    EXPECT_GE(x, 0.0);
    EXPECT_LE(x, p.max_rotor_thrust_n);
  }
}

TEST(Quadrotor, MotorLagIsFirstOrder) {
  // After one time constant a first-order lag covers 1 - 1/e = 63.2% of a step.
  const QuadrotorParams p;
  RotorThrusts f = {0, 0, 0, 0};
  const RotorThrusts cmd = {4, 4, 4, 4};
  const int n = static_cast<int>(std::round(p.motor_time_constant_s / 0.001));
  for (int i = 0; i < n; ++i) f = motor_lag_step(f, cmd, 0.001, p);
  EXPECT_NEAR(f[0], 4 * (1 - std::exp(-1.0)), 1e-6);
}

TEST(OdeWorld, ZeroCommandHoldsPositionWithin2cmFor10s) {
  OdeWorld world(QuadrotorParams{}, ControllerGains{});
  world.reset_drone(Eigen::Vector3d(1, -2, 1.5), 0.7);
  const Eigen::Vector3d p0 = world.state().p_WB;
  for (int i = 0; i < 50; ++i) world.step(VelocityCommand{}, PhysicsParams{});  // 50 x 0.2 s
  EXPECT_LT((world.state().p_WB - p0).norm(), 0.02);
}

TEST(OdeWorld, FreeFallMatchesGravityWithin1Percent) {
  // Motors off (a near-instant motor lag so thrust is gone at once), no drag:
  // z(t) = z0 - g t^2 / 2, so after 1 s the drop is 4.905 m.
  QuadrotorParams p;
  p.linear_drag_ns_per_m = 0.0;
  p.motor_time_constant_s = 1e-6;
  OdeWorld world(p, ControllerGains{});
  world.reset_drone(Eigen::Vector3d(0, 0, 10), 0.0);
  for (int i = 0; i < 100; ++i) world.step_open_loop({0, 0, 0, 0}, kDt);
  const double drop = 10.0 - world.state().p_WB.z();
  const double g_measured = 2.0 * drop;  // t = 1 s
  EXPECT_NEAR(g_measured, p.gravity_mps2, 0.01 * p.gravity_mps2);
}

TEST(OdeWorld, FallWithLinearDragMatchesClosedForm) {
  // m dv/dt = -m g - c v  =>  v(t) = -(m g / c)(1 - exp(-c t / m)).
  QuadrotorParams p;
  p.motor_time_constant_s = 1e-6;
  p.linear_drag_ns_per_m = 0.5;
  OdeWorld world(p, ControllerGains{});
  world.reset_drone(Eigen::Vector3d(0, 0, 20), 0.0);
  for (int i = 0; i < 200; ++i) world.step_open_loop({0, 0, 0, 0}, kDt);
  const double v_ref = -(p.mass_kg * p.gravity_mps2 / p.linear_drag_ns_per_m) *
                       (1 - std::exp(-p.linear_drag_ns_per_m * 2.0 / p.mass_kg));
  EXPECT_NEAR(world.state().v_WB_W.z(), v_ref, 0.01 * std::abs(v_ref));
}

// Bounds chosen from the issue: 90% within 1.0 s, < 15% overshoot, altitude within 0.1 m.
TEST(Controller, ForwardVelocityStepReaches90PercentWithin1s) {
  VelocityCommand cmd;
  cmd.u_mps = 1.5;
  const StepResponse r = run(cmd, 3.0, [](const BodyState& s) { return s.v_WB_W.x(); });
  EXPECT_LE(r.time_to(0.9 * 1.5), 1.0);
  EXPECT_LT(r.max_value, 1.15 * 1.5);
  EXPECT_LT(r.max_altitude_change, 0.1);
  EXPECT_NEAR(r.value.back(), 1.5, 0.03);  // settles
}

TEST(Controller, VerticalVelocityStepTracked) {
  // Climb at 1 m/s: same bounds; horizontal drift stays under 0.1 m.
  VelocityCommand cmd;
  cmd.w_mps = 1.0;
  const StepResponse r = run(cmd, 2.0, [](const BodyState& s) { return s.v_WB_W.z(); });
  EXPECT_LE(r.time_to(0.9), 1.0);
  EXPECT_LT(r.max_value, 1.15);
  EXPECT_LT((r.p_end - r.p_start).head<2>().norm(), 0.1);
  EXPECT_NEAR(r.value.back(), 1.0, 0.03);
}

TEST(Controller, YawRateStepTracked) {
  // Yaw at 1 rad/s: 90% within 0.5 s (rate loop only), < 15% overshoot, altitude +-5 cm.
  VelocityCommand cmd;
  cmd.r_radps = 1.0;
  const StepResponse r = run(cmd, 2.0, [](const BodyState& s) { return s.w_WB_B.z(); });
  EXPECT_LE(r.time_to(0.9), 0.5);
  EXPECT_LT(r.max_value, 1.15);
  EXPECT_LT(r.max_altitude_change, 0.05);
  EXPECT_NEAR(r.value.back(), 1.0, 0.03);
}

TEST(Controller, ForwardFlightFollowsTheHeading) {
  // Yawed 90 deg, "forward" is +y in W.
  OdeWorld world(QuadrotorParams{}, ControllerGains{});
  world.reset_drone(Eigen::Vector3d(0, 0, 1.5), M_PI / 2);
  VelocityCommand cmd;
  cmd.u_mps = 1.0;
  for (int i = 0; i < 15; ++i) world.step(cmd, PhysicsParams{});
  const BodyState s = world.state();
  EXPECT_NEAR(s.v_WB_W.y(), 1.0, 0.05);
  EXPECT_NEAR(s.v_WB_W.x(), 0.0, 0.05);
}

TEST(OdeWorld, KinematicModeTracksTheCommandExactly) {
  OdeWorld world(QuadrotorParams{}, ControllerGains{});
  world.reset_drone(Eigen::Vector3d(0, 0, 1.5), 0.0);
  PhysicsParams physics;
  physics.mode = DynamicsMode::kKinematic;
  VelocityCommand cmd;
  cmd.u_mps = 1.2;
  cmd.w_mps = -0.4;
  cmd.r_radps = 0.5;
  world.step(cmd, physics);
  const BodyState s = world.state();
  const double yaw = heading_of(s.q_WB);
  EXPECT_NEAR(yaw, 0.5 * 0.2, 1e-3);                  // r * 0.2 s
  EXPECT_NEAR(s.v_WB_W.head<2>().norm(), 1.2, 1e-9);  // speed exactly the command
  EXPECT_NEAR(s.v_WB_W.z(), -0.4, 1e-9);
  EXPECT_NEAR(s.p_WB.z(), 1.5 - 0.4 * 0.2, 1e-6);                   // climb rate integrated exactly
  EXPECT_NEAR((s.q_WB * Eigen::Vector3d::UnitZ()).z(), 1.0, 1e-9);  // upright
}

}  // namespace
}  // namespace navrl::sim
