#include "sysid/sysid.h"

#include <ceres/ceres.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <map>
#include <memory>
#include <random>
#include <sstream>
#include <stdexcept>

namespace navrl::sysid {
namespace {

constexpr double kNoSaturation = 1000.0;

// Bounds of the fitted parameters (sysid.h).
constexpr double kGainLo = 0.05, kGainHi = 20.0;
constexpr double kTauLo = 0.005, kTauHi = 10.0;
constexpr double kSatLo = 0.01, kSatHi = kNoSaturation;

struct Window {
  const Segment* seg;
  int k0, k1;  // samples [k0, k1): the model starts from meas[k0]
};

double median_period(const SysidData& data) {
  std::vector<double> dt;
  for (const Segment& s : data.segments)
    for (std::size_t k = 1; k < s.size(); ++k) dt.push_back(s.t[k] - s.t[k - 1]);
  if (dt.empty()) return 0.0;
  std::nth_element(dt.begin(), dt.begin() + static_cast<long>(dt.size() / 2), dt.end());
  return dt[dt.size() / 2];
}

std::vector<Window> windows_of(const SysidData& data, const FitOptions& o) {
  const double dt = median_period(data);
  const int by_time = dt > 0 ? static_cast<int>(o.window_s / dt) + 1 : 2;
  const int w = std::max(2, std::min(o.max_window_samples, by_time));
  std::vector<Window> out;
  for (const Segment& s : data.segments) {
    const int n = static_cast<int>(s.size());
    for (int k0 = 0; k0 + 1 < n; k0 += w - 1) out.push_back({&s, k0, std::min(n, k0 + w)});
  }
  return out;
}

sim::CommandHold hold_of(const Segment& s, int axis) {
  return sim::CommandHold{s.t.data(), s.cmd[static_cast<std::size_t>(axis)].data(),
                          static_cast<int>(s.size()), s.before[axis]};
}

// One sample k of a window: the model integrated from meas[k0] at t[k0] to t[k].
struct SampleResidual {
  const Segment* seg;
  int axis, k0, k;
  template <typename T>
  bool operator()(const T* gain_tau_dead, const T* saturation, T* residual) const {
    const T p[4] = {gain_tau_dead[0], gain_tau_dead[1], gain_tau_dead[2], saturation[0]};
    const auto& meas = seg->meas[static_cast<std::size_t>(axis)];
    const T y = sim::first_order_advance(T(meas[static_cast<std::size_t>(k0)]), p,
                                         hold_of(*seg, axis), seg->t[static_cast<std::size_t>(k0)],
                                         seg->t[static_cast<std::size_t>(k)]);
    residual[0] = y - meas[static_cast<std::size_t>(k)];
    return true;
  }
};

struct Solved {
  double cost = 0;
  int iterations = 0;
  bool usable = false;
};

Solved solve(ceres::Problem& problem, const FitOptions& o) {
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = o.max_iterations;
  so.function_tolerance = 1e-10;
  so.parameter_tolerance = 1e-10;
  so.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  return {summary.final_cost, static_cast<int>(summary.iterations.size()),
          summary.IsSolutionUsable()};
}

}  // namespace

std::size_t SysidData::samples() const {
  std::size_t n = 0;
  for (const Segment& s : segments) n += s.size();
  return n;
}

sim::FirstOrderParams SysidResult::params() const {
  return sim::FirstOrderParams{axes[0].params, axes[1].params, axes[2].params};
}

double window_rmse(const SysidData& data, int axis, const sim::FirstOrderAxis& a,
                   const FitOptions& options) {
  const double p[4] = {a.gain, a.time_constant_s, a.dead_time_s, a.saturation};
  double sum = 0;
  std::size_t n = 0;
  for (const Window& w : windows_of(data, options)) {
    for (int k = w.k0 + 1; k < w.k1; ++k) {
      double r = 0;
      SampleResidual{w.seg, axis, w.k0, k}(p, p + 3, &r);
      sum += r * r;
      ++n;
    }
  }
  return n ? std::sqrt(sum / static_cast<double>(n)) : 0.0;
}

AxisFit fit_axis(const SysidData& data, int axis, const FitOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::string name = kAxisNames[axis];
  const std::vector<Window> windows = windows_of(data, o);
  AxisFit fit;
  fit.windows = static_cast<int>(windows.size());
  double max_cmd = 0, min_cmd = 1e300, max_cmd_seen = -1e300;
  for (const Segment& s : data.segments) {
    for (std::size_t k = 0; k < s.size(); ++k) {
      const double c = s.cmd[static_cast<std::size_t>(axis)][k];
      max_cmd = std::max(max_cmd, std::abs(c));
      min_cmd = std::min(min_cmd, c);
      max_cmd_seen = std::max(max_cmd_seen, c);
    }
  }
  for (const Window& w : windows) fit.samples += w.k1 - w.k0 - 1;
  if (fit.samples < 20) {
    throw std::runtime_error("sysid: " + data.source + ": axis " + name + " has " +
                             std::to_string(fit.samples) +
                             " usable samples; at least 20 are needed (longer flights)");
  }
  if (!(max_cmd_seen - min_cmd > 1e-6)) {
    throw std::runtime_error("sysid: " + data.source + ": axis " + name +
                             " is commanded one constant value; its response cannot be "
                             "identified (the log needs command changes on every axis)");
  }

  // Parameters: {gain, time constant, dead time} and the saturation as its own block so
  // that it can be held constant.
  double gtd[3] = {1.0, 0.2, 0.02};
  double sat[1] = {kNoSaturation};
  auto build = [&](ceres::Problem& problem, double* g, double* s) {
    for (const Window& w : windows) {
      for (int k = w.k0 + 1; k < w.k1; ++k) {
        auto* cost = new ceres::AutoDiffCostFunction<SampleResidual, 1, 3, 1>(
            new SampleResidual{w.seg, axis, w.k0, k});
        problem.AddResidualBlock(cost, new ceres::HuberLoss(o.huber_delta), g, s);
      }
    }
    problem.SetParameterLowerBound(g, 0, kGainLo);
    problem.SetParameterUpperBound(g, 0, kGainHi);
    problem.SetParameterLowerBound(g, 1, kTauLo);
    problem.SetParameterUpperBound(g, 1, kTauHi);
    problem.SetParameterLowerBound(g, 2, 0.0);
    problem.SetParameterUpperBound(g, 2, sim::kMaxDeadTime_s);
    problem.SetParameterLowerBound(s, 0, kSatLo);
    problem.SetParameterUpperBound(s, 0, kSatHi);
  };

  // 1. No saturation.
  ceres::Problem::Options po;
  auto problem = std::make_unique<ceres::Problem>(po);
  build(*problem, gtd, sat);
  problem->SetParameterBlockConstant(sat);
  Solved best = solve(*problem, o);
  if (!best.usable) {
    throw std::runtime_error("sysid: " + data.source + ": axis " + name + ": the solver failed");
  }
  fit.iterations = best.iterations;
  double* g = gtd;  // the parameter blocks of `problem`
  double* sa = sat;

  // 2. Saturation free, started just above the largest measured value: kept only if it
  // explains the data better and actually clips targets.
  // Started at the 98th percentile of |measured| (robust to spikes): where a limit exists
  // the response sits at it, so some targets clip and the gradient moves it.
  std::vector<double> mags;
  for (const Segment& s : data.segments)
    for (double m : s.meas[static_cast<std::size_t>(axis)]) mags.push_back(std::abs(m));
  std::nth_element(mags.begin(), mags.begin() + static_cast<long>(0.98 * (mags.size() - 1)),
                   mags.end());
  const double p98 = mags[static_cast<std::size_t>(0.98 * (mags.size() - 1))];
  double gtd2[3] = {gtd[0], gtd[1], gtd[2]};
  double sat2[1] = {std::clamp(1.02 * p98, kSatLo * 2, kSatHi / 2)};
  auto problem2 = std::make_unique<ceres::Problem>(po);
  build(*problem2, gtd2, sat2);
  const Solved second = solve(*problem2, o);
  fit.iterations += second.iterations;
  if (second.usable && second.cost < 0.99 * best.cost && sat2[0] < 0.98 * gtd2[0] * max_cmd) {
    std::copy(gtd2, gtd2 + 3, gtd);
    sat[0] = sat2[0];
    g = gtd2;  // the blocks of problem2, for the covariance
    sa = sat2;
    problem = std::move(problem2);
    best = second;
    fit.saturation_reached = true;
  }

  fit.params = sim::FirstOrderAxis{gtd[0], gtd[1], gtd[2], sat[0]};
  // Standard deviations: Gauss-Newton covariance times the residual variance.
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.null_space_rank = -1;
  ceres::Covariance cov(co);
  std::vector<std::pair<const double*, const double*>> blocks{{g, g}};
  if (fit.saturation_reached) blocks.emplace_back(sa, sa);
  if (cov.Compute(blocks, problem.get())) {
    const double dof = std::max(1, fit.samples - (fit.saturation_reached ? 4 : 3));
    const double sigma2 = 2.0 * best.cost / dof;
    double c3[9];
    cov.GetCovarianceBlock(g, g, c3);
    for (int i = 0; i < 3; ++i) fit.stddev[i] = std::sqrt(std::max(0.0, c3[4 * i] * sigma2));
    if (fit.saturation_reached) {
      double c1 = 0;
      cov.GetCovarianceBlock(sa, sa, &c1);
      fit.stddev[3] = std::sqrt(std::max(0.0, c1 * sigma2));
    }
    fit.covariance_ok = true;
  }
  fit.rmse = window_rmse(data, axis, fit.params, o);
  // Reference: "the value stays where it was at the window's start" (a model that explains
  // nothing); gain tiny, time constant huge.
  fit.rmse_hold = window_rmse(data, axis, sim::FirstOrderAxis{1.0, 1e9, 0.0, kNoSaturation}, o);
  fit.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return fit;
}

SysidResult fit(const SysidData& data, const FitOptions& options) {
  SysidResult r;
  r.source = data.source;
  for (int a = 0; a < kAxes; ++a) r.axes[static_cast<std::size_t>(a)] = fit_axis(data, a, options);
  return r;
}

// --- CSV --------------------------------------------------------------------------------

SysidData read_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("sysid: cannot open '" + path + "'");
  auto split = [](const std::string& line) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) {
      const auto b = c.find_first_not_of(" \t\r"), e = c.find_last_not_of(" \t\r");
      cells.push_back(b == std::string::npos ? std::string() : c.substr(b, e - b + 1));
    }
    return cells;
  };
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error("sysid: '" + path + "' is empty");
  const std::vector<std::string> header = split(line);
  const char* required[] = {"time_s", "u_cmd", "w_cmd", "r_cmd", "u_meas", "w_meas", "r_meas"};
  int col[7];
  for (int i = 0; i < 7; ++i) {
    const auto it = std::find(header.begin(), header.end(), required[i]);
    if (it == header.end()) {
      throw std::runtime_error("sysid: '" + path + "' line 1: no column '" + required[i] +
                               "'; expected a header with time_s, u_cmd, w_cmd, r_cmd, u_meas, "
                               "w_meas, r_meas (and optionally segment)");
    }
    col[i] = static_cast<int>(it - header.begin());
  }
  const auto seg_it = std::find(header.begin(), header.end(), "segment");
  const int seg_col = seg_it == header.end() ? -1 : static_cast<int>(seg_it - header.begin());

  struct Row {
    double v[7];
    std::string segment;
  };
  std::vector<Row> rows;
  for (int line_no = 2; std::getline(in, line); ++line_no) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::vector<std::string> cells = split(line);
    Row row;
    for (int i = 0; i < 7; ++i) {
      const std::string where = "sysid: '" + path + "' line " + std::to_string(line_no) +
                                ", column '" + required[i] + "'";
      if (col[i] >= static_cast<int>(cells.size())) {
        throw std::runtime_error(where + ": missing (the line has " + std::to_string(cells.size()) +
                                 " cells)");
      }
      const std::string& c = cells[static_cast<std::size_t>(col[i])];
      char* end = nullptr;
      row.v[i] = std::strtod(c.c_str(), &end);
      if (c.empty() || *end != '\0') {
        throw std::runtime_error(where + ": '" + c + "' is not a number");
      }
      if (!std::isfinite(row.v[i])) throw std::runtime_error(where + ": '" + c + "' is not finite");
    }
    if (seg_col >= 0 && seg_col < static_cast<int>(cells.size()))
      row.segment = cells[static_cast<std::size_t>(seg_col)];
    if (!rows.empty() && rows.back().segment == row.segment && !(row.v[0] > rows.back().v[0])) {
      throw std::runtime_error("sysid: '" + path + "' line " + std::to_string(line_no) +
                               ": time_s " + cells[static_cast<std::size_t>(col[0])] +
                               " does not increase (previous " + std::to_string(rows.back().v[0]) +
                               "); expected strictly increasing times within a segment");
    }
    rows.push_back(row);
  }
  if (rows.size() < 2) throw std::runtime_error("sysid: '" + path + "' has fewer than 2 samples");
  // Median period over the file, then segments at `segment` changes and long gaps.
  std::vector<double> dt;
  for (std::size_t i = 1; i < rows.size(); ++i)
    if (rows[i].segment == rows[i - 1].segment) dt.push_back(rows[i].v[0] - rows[i - 1].v[0]);
  std::sort(dt.begin(), dt.end());
  const double med = dt.empty() ? 0.0 : dt[dt.size() / 2];
  SysidData data;
  data.source = path;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const bool fresh = i == 0 || rows[i].segment != rows[i - 1].segment ||
                       rows[i].v[0] - rows[i - 1].v[0] > 5 * med;
    if (fresh) {
      data.segments.emplace_back();
      for (int a = 0; a < kAxes; ++a) data.segments.back().before[a] = rows[i].v[1 + a];
    }
    Segment& s = data.segments.back();
    s.t.push_back(rows[i].v[0]);
    for (int a = 0; a < kAxes; ++a) {
      s.cmd[static_cast<std::size_t>(a)].push_back(rows[i].v[1 + a]);
      s.meas[static_cast<std::size_t>(a)].push_back(rows[i].v[4 + a]);
    }
  }
  return data;
}

void write_csv(const SysidData& data, const std::string& path) {
  std::ofstream out(path);
  out << "segment,time_s,u_cmd,w_cmd,r_cmd,u_meas,w_meas,r_meas\n" << std::setprecision(9);
  for (std::size_t i = 0; i < data.segments.size(); ++i) {
    const Segment& s = data.segments[i];
    for (std::size_t k = 0; k < s.size(); ++k) {
      out << i << ',' << s.t[k];
      for (const auto& c : s.cmd) out << ',' << c[k];
      for (const auto& m : s.meas) out << ',' << m[k];
      out << '\n';
    }
  }
  out.close();
  if (!out) throw std::runtime_error("sysid: cannot write '" + path + "'");
}

// --- params.yaml ------------------------------------------------------------------------

void write_params_yaml(const SysidResult& r, const std::string& path) {
  YAML::Emitter y;
  y << YAML::Comment(
           "navrl sysid: closed-loop first-order model per axis (sim/first_order.h); "
           "fly it with sim.dynamics=first_order sim.first_order_params=THIS_FILE")
    << YAML::BeginMap << YAML::Key << "source" << YAML::Value << r.source;
  for (int a = 0; a < kAxes; ++a) {
    const AxisFit& f = r.axes[static_cast<std::size_t>(a)];
    y << YAML::Key << kAxisNames[a] << YAML::Value << YAML::BeginMap;
    y << YAML::Key << "gain" << YAML::Value << f.params.gain;
    y << YAML::Key << "time_constant_s" << YAML::Value << f.params.time_constant_s;
    y << YAML::Key << "dead_time_s" << YAML::Value << f.params.dead_time_s;
    y << YAML::Key << "saturation" << YAML::Value << f.params.saturation;
    y << YAML::Key << "saturation_reached" << YAML::Value << f.saturation_reached;
    y << YAML::Key << "stddev" << YAML::Value << YAML::Flow << YAML::BeginMap;
    const char* names[4] = {"gain", "time_constant_s", "dead_time_s", "saturation"};
    for (int i = 0; i < 4; ++i) y << YAML::Key << names[i] << YAML::Value << f.stddev[i];
    y << YAML::EndMap;
    y << YAML::Key << "rmse" << YAML::Value << f.rmse;
    y << YAML::Key << "rmse_hold" << YAML::Value << f.rmse_hold;
    y << YAML::Key << "samples" << YAML::Value << f.samples;
    y << YAML::Key << "windows" << YAML::Value << f.windows;
    y << YAML::EndMap;
  }
  y << YAML::EndMap;
  std::ofstream out(path);
  out << y.c_str() << "\n";
  out.close();
  if (!out) throw std::runtime_error("sysid: cannot write '" + path + "'");
}

}  // namespace navrl::sysid

namespace navrl::sysid {

SysidData excite(const sim::QuadrotorParams& quad, const sim::ControllerGains& gains,
                 const sim::PhysicsParams& physics, const sim::ActionScale& scale,
                 const ExciteOptions& o) {
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0), coin(0.0, 1.0);
  std::uniform_int_distribution<int> hold(1, std::max(1, o.max_hold_steps));
  const double limit[3] = {scale.u_max_mps, scale.w_max_mps, scale.r_max_radps};
  sim::OdeWorld world(quad, gains);  // no scene: nothing to hit
  const double dt = physics.step_s();
  const int steps = std::max(3, static_cast<int>(o.flight_s / dt));
  SysidData data;
  data.source = "excitation flight (seed " + std::to_string(o.seed) + ")";
  for (double flown = 0; flown < o.duration_s; flown += steps * dt) {
    world.reset_drone(Eigen::Vector3d(0, 0, 50.0), 0.0);  // high up: never the ground
    Segment seg;
    double c[3] = {0, 0, 0};
    int left[3] = {0, 0, 0};
    for (int k = 0; k < steps; ++k) {
      for (int a = 0; a < kAxes; ++a) {
        if (left[a]-- <= 0) {
          c[a] = coin(rng) < o.zero_fraction ? 0.0 : unit(rng) * limit[a];
          left[a] = hold(rng) - 1;
        }
      }
      // The RL step's physics in pieces of `sample_every` steps, a sample before each.
      sim::PhysicsParams piece = physics;
      piece.substeps = std::max(1, std::min(o.sample_every, physics.substeps));
      for (int done = 0; done < physics.substeps; done += piece.substeps) {
        const sim::BodyState s = world.state();
        const double yaw = sim::heading_of(s.q_WB);
        const double meas[3] = {s.v_WB_W.x() * std::cos(yaw) + s.v_WB_W.y() * std::sin(yaw),
                                s.v_WB_W.z(), s.w_WB_B.z()};
        seg.t.push_back(k * dt + done * physics.dt_s);
        for (int a = 0; a < kAxes; ++a) {
          seg.cmd[static_cast<std::size_t>(a)].push_back(c[a]);
          seg.meas[static_cast<std::size_t>(a)].push_back(meas[a]);
        }
        world.step(sim::VelocityCommand{c[0], c[1], c[2]}, piece);
      }
    }
    data.segments.push_back(std::move(seg));
  }
  return data;
}

}  // namespace navrl::sysid
