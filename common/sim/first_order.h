#pragma once
// The closed-loop velocity response of a drone and its autopilot as one first-order system
// per commanded axis (forward u, vertical w, yaw rate r), the model Aerial Gym trains its
// navigation policies on and `navrl sysid` identifies from flight logs:
//
//   dy/dt = (sat_S(K c(t - d)) - y(t)) / tau
//
// y the measured value (m/s or rad/s), c the command held constant between command times
// (zero-order hold, as an autopilot receives it), K the gain, tau the time constant [s], d
// the dead time [s] and sat_S clipping to [-S, S]. first_order_advance() integrates it
// exactly over any interval. It is templated on the scalar so that the fit (Ceres
// automatic differentiation, common/sysid/) and the simulator (sim.dynamics=first_order,
// sim/ode_world.h) run the same code: what sysid identifies is what the drone then flies.

#include <algorithm>
#include <cmath>
#include <string>

namespace navrl::sim {

struct FirstOrderAxis {
  double gain = 1.0;
  double time_constant_s = 0.2;
  double dead_time_s = 0.0;
  double saturation = 10.0;  // |output| limit, in the axis' unit
};

struct FirstOrderParams {
  FirstOrderAxis u;  // forward speed in the heading frame [m/s]
  FirstOrderAxis w;  // vertical speed [m/s]
  FirstOrderAxis r;  // yaw rate [rad/s]
};

// navrl sysid's fit of the rigid_body mode (ODE rigid body, cascaded controller, motor lag),
// what sim.dynamics=first_order flies without sim.first_order_params
// (tests/common/sysid_test.cpp checks that it still describes that mode).
FirstOrderParams rigid_body_first_order();

// The dead time the simulator keeps command history for; sysid bounds its fit to it.
inline constexpr double kMaxDeadTime_s = 1.0;

// params.yaml as navrl sysid writes it (axes u, w, r with gain, time_constant_s,
// dead_time_s, saturation; extra keys such as standard deviations are ignored). Throws
// std::runtime_error naming the file and the key for a missing file, key or bad value.
FirstOrderParams read_first_order_params(const std::string& path);

namespace detail {
inline double value_of(double x) { return x; }
template <typename Jet>
double value_of(const Jet& x) {
  return x.a;  // ceres::Jet: the value part
}
}  // namespace detail

// One axis' command history: value[i] holds from time[i] until time[i + 1] (the last one
// for ever); before time[0] the command is `before`.
struct CommandHold {
  const double* time = nullptr;
  const double* value = nullptr;
  int n = 0;
  double before = 0.0;
};

// y(t1) from y(t0) under the delayed held command. p = {K, tau, d, S}. Exact: the delayed
// command is piecewise constant, and between its switching times t_i + d the response
// relaxes exponentially to sat(K c_i).
template <typename T>
T first_order_advance(T y, const T* p, const CommandHold& c, double t0, double t1) {
  using std::exp;
  const T& K = p[0];
  const T& tau = p[1];
  const T& d = p[2];
  const T& S = p[3];
  const double dv = detail::value_of(d);
  // The command active at t0 - d: the last j with time[j] <= t0 - d (-1: `before`).
  int j = static_cast<int>(std::upper_bound(c.time, c.time + c.n, t0 - dv) - c.time) - 1;
  T t = T(t0);
  while (true) {
    const double cmd = j < 0 ? c.before : c.value[j];
    T target = K * cmd;
    if (target > S) target = S;
    if (target < -S) target = -S;
    const bool switch_inside = j + 1 < c.n && c.time[j + 1] + dv < t1;
    const T t_end = switch_inside ? T(c.time[j + 1]) + d : T(t1);
    y = target + (y - target) * exp(-(t_end - t) / tau);
    if (!switch_inside) return y;
    t = t_end;
    ++j;
  }
}

}  // namespace navrl::sim
