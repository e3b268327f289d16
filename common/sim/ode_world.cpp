#include "sim/ode_world.h"

#include <ode/ode.h>

#include <mutex>
#include <stdexcept>
#include <vector>

namespace navrl::sim {
namespace {

void init_ode_once() {
  static std::once_flag once;
  std::call_once(once, [] { dInitODE2(0); });
}

constexpr int kMaxContacts = 8;
constexpr double kGroundFriction = 0.5;

}  // namespace

struct OdeWorld::Handles {
  dWorldID world = nullptr;
  dSpaceID space = nullptr;
  dJointGroupID contacts = nullptr;
  dBodyID body = nullptr;
  dGeomID drone = nullptr;
  dTriMeshDataID mesh_data = nullptr;
  dGeomID scene = nullptr;
  // ODE keeps pointers into these, so they live as long as the trimesh.
  std::vector<float> vertices;
  std::vector<dTriIndex> indices;
  bool touched = false;

  ~Handles() {
    if (scene) dGeomDestroy(scene);
    if (mesh_data) dGeomTriMeshDataDestroy(mesh_data);
    if (drone) dGeomDestroy(drone);
    if (body) dBodyDestroy(body);
    if (contacts) dJointGroupDestroy(contacts);
    if (space) dSpaceDestroy(space);
    if (world) dWorldDestroy(world);
  }
};

OdeWorld::OdeWorld(const QuadrotorParams& quad, const ControllerGains& gains)
    : h_(std::make_unique<Handles>()), quad_(quad), gains_(gains) {
  init_ode_once();
  h_->world = dWorldCreate();
  dWorldSetGravity(h_->world, 0, 0, -quad_.gravity_mps2);
  h_->space = dSimpleSpaceCreate(nullptr);
  h_->contacts = dJointGroupCreate(0);
  h_->body = dBodyCreate(h_->world);
  dMass m;
  dMassSetZero(&m);
  dMassSetParameters(&m, quad_.mass_kg, 0, 0, 0, quad_.inertia_kgm2.x(), quad_.inertia_kgm2.y(),
                     quad_.inertia_kgm2.z(), 0, 0, 0);
  dBodySetMass(h_->body, &m);
  // The airframe box of sim/collision_body.h, attached to the body so it yaws and tilts
  // with it (ODE collides boxes with trimeshes).
  const CollisionBody& b = quad_.body;
  if (!(b.length_m > 0 && b.width_m > 0 && b.height_m > 0)) {
    throw std::invalid_argument("OdeWorld: collision body dimensions must be positive");
  }
  h_->drone = dCreateBox(h_->space, b.length_m, b.width_m, b.height_m);
  dGeomSetBody(h_->drone, h_->body);
  reset_drone(Eigen::Vector3d(0, 0, 1.5), 0.0);
}

OdeWorld::~OdeWorld() = default;

void OdeWorld::set_scene(const TriangleMesh& scene_W) {
  if (h_->scene) {
    dGeomDestroy(h_->scene);
    h_->scene = nullptr;
  }
  if (h_->mesh_data) {
    dGeomTriMeshDataDestroy(h_->mesh_data);
    h_->mesh_data = nullptr;
  }
  h_->vertices.resize(scene_W.vertices.size() * 3);
  for (std::size_t i = 0; i < scene_W.vertices.size(); ++i) {
    for (int k = 0; k < 3; ++k) h_->vertices[3 * i + k] = scene_W.vertices[i][k];
  }
  h_->indices.resize(scene_W.triangles.size() * 3);
  for (std::size_t i = 0; i < scene_W.triangles.size(); ++i) {
    for (int k = 0; k < 3; ++k)
      h_->indices[3 * i + k] = static_cast<dTriIndex>(scene_W.triangles[i][k]);
  }
  if (scene_W.triangles.empty()) return;
  h_->mesh_data = dGeomTriMeshDataCreate();
  dGeomTriMeshDataBuildSingle(h_->mesh_data, h_->vertices.data(), 3 * sizeof(float),
                              static_cast<int>(scene_W.vertices.size()), h_->indices.data(),
                              static_cast<int>(h_->indices.size()), 3 * sizeof(dTriIndex));
  h_->scene = dCreateTriMesh(h_->space, h_->mesh_data, nullptr, nullptr, nullptr);
}

void OdeWorld::reset_drone(const Eigen::Vector3d& p_WB, double yaw_rad) {
  BodyState s;
  s.p_WB = p_WB;
  s.q_WB = yaw_rotation(yaw_rad);
  set_state(s);
  thrusts_.fill(quad_.hover_rotor_thrust_n());
  fo_ = FirstOrderState{};
}

void OdeWorld::set_state(const BodyState& s) {
  dBodySetPosition(h_->body, s.p_WB.x(), s.p_WB.y(), s.p_WB.z());
  const Eigen::Quaterniond q = s.q_WB.normalized();
  const dReal dq[4] = {q.w(), q.x(), q.y(), q.z()};
  dBodySetQuaternion(h_->body, dq);
  dBodySetLinearVel(h_->body, s.v_WB_W.x(), s.v_WB_W.y(), s.v_WB_W.z());
  const Eigen::Vector3d w_W = q * s.w_WB_B;  // ODE keeps angular velocity in W
  dBodySetAngularVel(h_->body, w_W.x(), w_W.y(), w_W.z());
}

BodyState OdeWorld::state() const {
  BodyState s;
  const dReal* p = dBodyGetPosition(h_->body);
  const dReal* q = dBodyGetQuaternion(h_->body);
  const dReal* v = dBodyGetLinearVel(h_->body);
  const dReal* w = dBodyGetAngularVel(h_->body);
  s.p_WB = Eigen::Vector3d(p[0], p[1], p[2]);
  s.q_WB = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized();
  s.v_WB_W = Eigen::Vector3d(v[0], v[1], v[2]);
  s.w_WB_B = s.q_WB.conjugate() * Eigen::Vector3d(w[0], w[1], w[2]);
  return s;
}

bool OdeWorld::physics_step(const RotorThrusts& command, double dt_s) {
  thrusts_ = motor_lag_step(thrusts_, command, dt_s, quad_);
  const BodyWrench w = rotor_wrench(thrusts_, quad_);
  dBodyAddRelForce(h_->body, 0, 0, w.thrust_n);
  dBodyAddRelTorque(h_->body, w.torque_B.x(), w.torque_B.y(), w.torque_B.z());
  const dReal* v = dBodyGetLinearVel(h_->body);
  const double c = quad_.linear_drag_ns_per_m;
  dBodyAddForce(h_->body, -c * v[0], -c * v[1], -c * v[2]);

  h_->touched = false;
  if (h_->scene) {
    dSpaceCollide2(h_->drone, h_->scene, h_.get(), [](void* data, dGeomID a, dGeomID b) {
      auto* h = static_cast<Handles*>(data);
      dContact contact[kMaxContacts];
      const int n = dCollide(a, b, kMaxContacts, &contact[0].geom, sizeof(dContact));
      for (int i = 0; i < n; ++i) {
        contact[i].surface.mode = dContactBounce;
        contact[i].surface.mu = kGroundFriction;
        contact[i].surface.bounce = 0.1;
        contact[i].surface.bounce_vel = 0.1;
        dJointID j = dJointCreateContact(h->world, h->contacts, &contact[i]);
        dJointAttach(j, dGeomGetBody(contact[i].geom.g1), dGeomGetBody(contact[i].geom.g2));
      }
      if (n > 0) h->touched = true;
    });
  }
  dWorldStep(h_->world, dt_s);
  dJointGroupEmpty(h_->contacts);
  return h_->touched;
}

bool OdeWorld::step_open_loop(const RotorThrusts& command, double dt_s) {
  return physics_step(command, dt_s);
}

bool OdeWorld::velocity_override_step(double u, double w, double r, double dt_s) {
  BodyState s = state();
  const double yaw = heading_of(s.q_WB);
  s.q_WB = yaw_rotation(yaw);
  s.v_WB_W = yaw_rotation(yaw) * Eigen::Vector3d(u, 0.0, w);
  s.w_WB_B = Eigen::Vector3d(0, 0, r);
  set_state(s);
  // Gravity is cancelled exactly by hover thrust, drag by its own feed-forward.
  RotorThrusts hover;
  hover.fill(quad_.hover_rotor_thrust_n());
  thrusts_ = hover;
  dBodyAddForce(h_->body, quad_.linear_drag_ns_per_m * s.v_WB_W.x(),
                quad_.linear_drag_ns_per_m * s.v_WB_W.y(),
                quad_.linear_drag_ns_per_m * s.v_WB_W.z());
  return physics_step(hover, dt_s);
}

bool OdeWorld::first_order_step(const VelocityCommand& cmd, const PhysicsParams& physics) {
  const FirstOrderAxis* axes[3] = {&physics.first_order.u, &physics.first_order.w,
                                   &physics.first_order.r};
  const double c[3] = {cmd.u_mps, cmd.w_mps, cmd.r_radps};
  FirstOrderState& f = fo_;
  f.time.push_back(f.t_s);
  for (int a = 0; a < 3; ++a) f.cmd[a].push_back(c[a]);
  // Drop commands whose delayed effect has passed: the newest one already active at
  // t - d_max stays (it is still the input until its successor takes over).
  while (f.time.size() >= 2 && f.time[1] + kMaxDeadTime_s <= f.t_s) {
    f.time.pop_front();
    for (auto& q : f.cmd) q.pop_front();
  }
  // The history as arrays, once per RL step (not per physics step).
  const std::vector<double> t(f.time.begin(), f.time.end());
  const std::vector<double> cmds[3] = {{f.cmd[0].begin(), f.cmd[0].end()},
                                       {f.cmd[1].begin(), f.cmd[1].end()},
                                       {f.cmd[2].begin(), f.cmd[2].end()}};
  bool touched = false;
  for (int i = 0; i < physics.substeps; ++i) {
    const double t0 = f.t_s + i * physics.dt_s, t1 = t0 + physics.dt_s;
    for (int a = 0; a < 3; ++a) {
      const std::vector<double>& v = cmds[a];
      const double p[4] = {axes[a]->gain, axes[a]->time_constant_s, axes[a]->dead_time_s,
                           axes[a]->saturation};
      // Before the first command of the episode the drone hovers: command 0.
      f.y[a] = first_order_advance(
          f.y[a], p, CommandHold{t.data(), v.data(), static_cast<int>(t.size()), 0.0}, t0, t1);
    }
    touched |= velocity_override_step(f.y[0], f.y[1], f.y[2], physics.dt_s);
  }
  f.t_s += physics.step_s();
  return touched;
}

bool OdeWorld::step(const VelocityCommand& cmd, const PhysicsParams& physics) {
  if (physics.mode == DynamicsMode::kFirstOrder) return first_order_step(cmd, physics);
  bool touched = false;
  for (int i = 0; i < physics.substeps; ++i) {
    if (physics.mode == DynamicsMode::kKinematic) {
      // Thesis §6.2.1: the body velocity is overridden by the command (upright, yaw rate r).
      touched |= velocity_override_step(cmd.u_mps, cmd.w_mps, cmd.r_radps, physics.dt_s);
    } else {
      touched |= physics_step(velocity_controller(state(), cmd, quad_, gains_), physics.dt_s);
    }
  }
  return touched;
}

}  // namespace navrl::sim
