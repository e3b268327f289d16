#pragma once
// System identification for sim-to-real (`navrl sysid`): fits, per commanded axis, the
// closed-loop first-order model of sim/first_order.h (gain, time constant, dead time,
// saturation) to commanded vs measured velocities with Ceres.
//
// Fit: output error over windows. The data are cut into windows of at most `window_s`
// (and `max_window_samples`); in each, the model starts from the measured value at the
// window's first sample and is integrated exactly under the logged commands (with their
// history before the window, for the dead time), and every later sample of the window is
// one residual block (prediction - measurement) under a Huber loss, so a spike in the
// measurements costs linearly, not quadratically. Automatic differentiation; the dead time is
// differentiable because the switching times of the delayed command move with it. Bounds:
// gain [0.05, 20], time constant [5 ms, 10 s], dead time [0, kMaxDeadTime_s], saturation
// [0.01, 1000]. Standard deviations from ceres::Covariance (the Gauss-Newton covariance at
// the optimum scaled by the residual variance).
//
// Saturation is only identifiable if the commands drove the response into it: it is fitted
// only when freeing it lowers the cost by more than 1 % and it clips some of the targets;
// otherwise it is reported as not reached and written as 1000 (no limit).

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "sim/first_order.h"
#include "sim/ode_world.h"
#include "sim/task.h"

namespace navrl::sysid {

inline constexpr int kAxes = 3;  // u (forward, heading frame), w (vertical), r (yaw rate)
inline constexpr const char* kAxisNames[kAxes] = {"u", "w", "r"};

// Samples of one flight: time [s] strictly increasing; at sample k the command cmd[k] (held
// until the next sample) and the measured value meas[k]. `before`: the command before the
// first sample (0 for a flight that starts at rest, as navrl episodes do).
struct Segment {
  std::vector<double> t;
  std::array<std::vector<double>, kAxes> cmd, meas;
  double before[kAxes] = {0, 0, 0};
  std::size_t size() const { return t.size(); }
};

struct SysidData {
  std::string source;  // file it came from, for messages
  std::vector<Segment> segments;
  std::size_t samples() const;
};

// Plain CSV (documented in README, System identification): a header naming at least
// time_s, u_cmd, w_cmd, r_cmd, u_meas, w_meas, r_meas (any order, extra columns ignored,
// optional `segment` column: a change starts a new flight); one sample per line, body-frame
// values in m/s and rad/s (u forward horizontal speed, w vertical speed, r yaw rate). A time
// gap over 5x the median sample period also starts a new segment. Throws std::runtime_error
// naming the file, line and column for a missing column, a non-number, a non-finite value or
// time that does not increase.
SysidData read_csv(const std::string& path);
void write_csv(const SysidData& data, const std::string& path);

// navrl experience logs (navrl record): every env of every actor as segments of episodes,
// u/w/r measured from the logged state (v_GB_B, q_GB, w_GB_B) and the command as the env
// applied it (action clipped to [-1, 1] times `scale`). Sample period `step_s`.
SysidData read_experience_log(const std::string& path, const sim::ActionScale& scale,
                              double step_s);

// Excitation flight in an empty world (no obstacles): random commands within the action
// limits, each held for 1-`max_hold_steps` RL steps (uniform within +-limit, or 0 with
// probability `zero_fraction`), sampled every `sample_every` physics steps (a flight log's
// rate; navrl's experience logs sample once per RL step, 20 physics steps). For fitting a mode
// of the simulator itself (tests, the built-in rigid_body fit) and as an example of the data
// a real excitation flight should give.
struct ExciteOptions {
  double duration_s = 600;
  double flight_s = 20;  // one segment per flight; the drone restarts at rest
  int max_hold_steps = 5;
  double zero_fraction = 0.2;
  int sample_every = 5;  // physics steps per sample (5 x 10 ms: 20 Hz)
  std::uint64_t seed = 1;
};
SysidData excite(const sim::QuadrotorParams& quad, const sim::ControllerGains& gains,
                 const sim::PhysicsParams& physics, const sim::ActionScale& scale,
                 const ExciteOptions& options);

struct FitOptions {
  double window_s = 5.0;
  int max_window_samples = 128;
  double huber_delta = 0.05;  // [m/s or rad/s]: residuals beyond this cost linearly
  int max_iterations = 100;
};

struct AxisFit {
  sim::FirstOrderAxis params;
  double stddev[4] = {0, 0, 0, 0};  // gain, time constant, dead time, saturation (0: not fitted)
  bool saturation_reached = false;
  bool covariance_ok = false;
  double rmse = 0;       // window prediction error at the optimum
  double rmse_hold = 0;  // the same for "measurement stays at the window's first value"
  int samples = 0, windows = 0, iterations = 0;
  double seconds = 0;  // solver wall time
};

struct SysidResult {
  std::string source;
  std::array<AxisFit, kAxes> axes;
  sim::FirstOrderParams params() const;
};

// Throws std::runtime_error if an axis has too few samples (< 20) or no command change.
AxisFit fit_axis(const SysidData& data, int axis, const FitOptions& options);
SysidResult fit(const SysidData& data, const FitOptions& options);

// RMSE of `p` predicting `axis` of `data` window by window (as the fit measures it).
double window_rmse(const SysidData& data, int axis, const sim::FirstOrderAxis& p,
                   const FitOptions& options);

// params.yaml: read by sim.first_order_params (sim::read_first_order_params).
void write_params_yaml(const SysidResult& r, const std::string& path);

}  // namespace navrl::sysid
