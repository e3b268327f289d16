// The first-order model (sim/first_order.h), its identification (sysid/sysid.h) and the
// first_order simulator mode that flies it.
#include "sysid/sysid.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

namespace navrl::sysid {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("navrl_sysid_" + name + "_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

double advance(const sim::FirstOrderAxis& a, const std::vector<double>& t,
               const std::vector<double>& c, double y, double t0, double t1, double before = 0) {
  const double p[4] = {a.gain, a.time_constant_s, a.dead_time_s, a.saturation};
  return sim::first_order_advance(
      y, p, sim::CommandHold{t.data(), c.data(), static_cast<int>(t.size()), before}, t0, t1);
}

TEST(FirstOrder, StepResponseWithDeadTimeIsTheClosedForm) {
  const sim::FirstOrderAxis a{0.8, 0.3, 0.1, 10.0};
  const std::vector<double> t{0.0}, c{1.5};
  for (double T : {0.05, 0.1, 0.25, 0.7, 2.0}) {
    const double expect = T <= 0.1 ? 0.0 : 0.8 * 1.5 * (1 - std::exp(-(T - 0.1) / 0.3));
    EXPECT_NEAR(advance(a, t, c, 0.0, 0.0, T), expect, 1e-12) << T;
    // Integrating in 0.01 s pieces gives the same value (exact, not an approximation).
    double y = 0;
    for (double s = 0; s < T - 1e-12; s += 0.01) y = advance(a, t, c, y, s, std::min(T, s + 0.01));
    EXPECT_NEAR(y, expect, 1e-9) << T;
  }
}

TEST(FirstOrder, SaturationLimitsTheTarget) {
  const sim::FirstOrderAxis a{1.0, 0.1, 0.0, 0.5};
  const std::vector<double> t{0.0}, c{-2.0};
  EXPECT_NEAR(advance(a, t, c, 0.0, 0.0, 5.0), -0.5, 1e-9);
}

TEST(FirstOrder, CommandsBeforeTheHistoryAreTheHoldValue) {
  const sim::FirstOrderAxis a{1.0, 0.2, 0.3, 10.0};
  const std::vector<double> t{1.0}, c{0.0};
  // Until 1.0 + 0.3 the delayed command is `before` = 1.
  EXPECT_NEAR(advance(a, t, c, 0.0, 0.0, 1.3, 1.0), 1 - std::exp(-1.3 / 0.2), 1e-12);
}

// Synthetic flights of a known model at 50 Hz, commands held 0.2-1 s, Gaussian noise and a
// few spikes on the measurements.
SysidData synthetic(const sim::FirstOrderParams& p, double noise, double seconds,
                    std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, noise);
  std::uniform_real_distribution<double> u(-1.0, 1.0), hold(0.2, 1.0), coin(0, 1);
  const sim::FirstOrderAxis axes[3] = {p.u, p.w, p.r};
  SysidData d;
  d.source = "synthetic";
  const double dt = 0.02;
  for (double flown = 0; flown < seconds; flown += 20.0) {
    Segment s;
    double y[3] = {0, 0, 0}, next_change[3] = {0, 0, 0}, c[3] = {0, 0, 0};
    std::vector<double> ct[3], cv[3];
    for (int k = 0; k < 1000; ++k) {
      const double t = k * dt;
      if (k > 0) {
        for (int a = 0; a < 3; ++a) y[a] = advance(axes[a], ct[a], cv[a], y[a], t - dt, t);
      }
      for (int a = 0; a < 3; ++a) {
        if (t >= next_change[a] - 1e-9) {
          c[a] = u(rng);
          next_change[a] = t + hold(rng);
        }
        ct[a].push_back(t);
        cv[a].push_back(c[a]);
      }
      s.t.push_back(t);
      for (int a = 0; a < 3; ++a) {
        s.cmd[static_cast<std::size_t>(a)].push_back(c[a]);
        const double spike = coin(rng) < 0.005 ? 0.5 : 0.0;
        s.meas[static_cast<std::size_t>(a)].push_back(y[a] + n(rng) + spike);
      }
    }
    d.segments.push_back(std::move(s));
  }
  return d;
}

TEST(Sysid, RecoversSyntheticParametersWithNoiseWithin5Percent) {
  sim::FirstOrderParams truth;
  truth.u = {0.9, 0.35, 0.12, 1000.0};
  truth.w = {1.1, 0.20, 0.06, 0.6};  // commands up to 1.1: saturated
  truth.r = {1.0, 0.08, 0.04, 1000.0};
  const SysidData d = synthetic(truth, 0.02, 400.0, 7);
  const SysidResult r = fit(d, FitOptions{});
  const sim::FirstOrderAxis want[3] = {truth.u, truth.w, truth.r};
  for (int a = 0; a < kAxes; ++a) {
    const AxisFit& f = r.axes[static_cast<std::size_t>(a)];
    SCOPED_TRACE(kAxisNames[a]);
    EXPECT_NEAR(f.params.gain, want[a].gain, 0.05 * want[a].gain);
    EXPECT_NEAR(f.params.time_constant_s, want[a].time_constant_s, 0.05 * want[a].time_constant_s);
    EXPECT_NEAR(f.params.dead_time_s, want[a].dead_time_s, 0.05 * want[a].dead_time_s);
    EXPECT_TRUE(f.covariance_ok);
    EXPECT_GT(f.stddev[0], 0.0);
    // The estimates lie within a few of their standard deviations of the truth.
    EXPECT_LT(std::abs(f.params.gain - want[a].gain), 6 * f.stddev[0] + 1e-3);
  }
  EXPECT_TRUE(r.axes[1].saturation_reached);
  EXPECT_NEAR(r.axes[1].params.saturation, 0.6, 0.03);
  EXPECT_FALSE(r.axes[0].saturation_reached);
  EXPECT_FALSE(r.axes[2].saturation_reached);
}

sim::PhysicsParams physics(sim::DynamicsMode mode) {
  sim::PhysicsParams p;
  p.mode = mode;
  return p;
}

// What sim.dynamics=first_order flies is what sysid fits: an excitation flight of that
// mode (OdeWorld, the simulator's code path) gives back its parameters.
TEST(Sysid, FirstOrderModeOfTheSimulatorIsRecovered) {
  sim::PhysicsParams p = physics(sim::DynamicsMode::kFirstOrder);
  p.first_order.u = {0.8, 0.4, 0.15, 1000.0};
  p.first_order.w = {1.2, 0.25, 0.05, 1000.0};
  p.first_order.r = {0.9, 0.12, 0.02, 1000.0};
  ExciteOptions x;
  x.duration_s = 300;
  const SysidData d =
      excite(sim::QuadrotorParams{}, sim::ControllerGains{}, p, sim::ActionScale{}, x);
  const SysidResult r = fit(d, FitOptions{});
  const sim::FirstOrderAxis want[3] = {p.first_order.u, p.first_order.w, p.first_order.r};
  for (int a = 0; a < kAxes; ++a) {
    const AxisFit& f = r.axes[static_cast<std::size_t>(a)];
    SCOPED_TRACE(kAxisNames[a]);
    EXPECT_NEAR(f.params.gain, want[a].gain, 0.01 * want[a].gain);
    EXPECT_NEAR(f.params.time_constant_s, want[a].time_constant_s, 0.01 * want[a].time_constant_s);
    EXPECT_NEAR(f.params.dead_time_s, want[a].dead_time_s, 0.002);
    EXPECT_LT(f.rmse, 1e-3);
  }
}

// The rigid-body mode (ODE, cascaded controller, motor lag) is not first order, but close:
// the fitted model predicts a held-out flight to within 0.07 m/s (u, w) and 0.07 rad/s (r)
// over 5 s windows (measured: 0.04-0.05), a tenth of what "no change" misses by, and the built-in
// rigid_body_first_order() still describes it as well as a fresh fit.
TEST(Sysid, RigidBodyModeIsDescribedByItsFirstOrderFit) {
  ExciteOptions x;
  x.duration_s = 300;
  const sim::PhysicsParams p = physics(sim::DynamicsMode::kRigidBody);
  const SysidData train =
      excite(sim::QuadrotorParams{}, sim::ControllerGains{}, p, sim::ActionScale{}, x);
  x.seed = 2;
  const SysidData held_out =
      excite(sim::QuadrotorParams{}, sim::ControllerGains{}, p, sim::ActionScale{}, x);
  const FitOptions o;
  const SysidResult r = fit(train, o);
  const sim::FirstOrderParams builtin = sim::rigid_body_first_order();
  const sim::FirstOrderAxis builtin_axes[3] = {builtin.u, builtin.w, builtin.r};
  for (int a = 0; a < kAxes; ++a) {
    SCOPED_TRACE(kAxisNames[a]);
    const double rmse = window_rmse(held_out, a, r.axes[static_cast<std::size_t>(a)].params, o);
    EXPECT_LT(rmse, 0.07);
    EXPECT_LT(rmse, 0.15 * r.axes[static_cast<std::size_t>(a)].rmse_hold);
    EXPECT_LT(window_rmse(held_out, a, builtin_axes[a], o), 1.1 * rmse + 2e-3);
  }
}

TEST(Sysid, CsvRoundTripAndClearErrors) {
  const fs::path dir = temp_dir("csv");
  sim::FirstOrderParams truth;
  const SysidData d = synthetic(truth, 0.0, 40.0, 3);
  write_csv(d, (dir / "ok.csv").string());
  const SysidData back = read_csv((dir / "ok.csv").string());
  ASSERT_EQ(back.segments.size(), d.segments.size());
  EXPECT_EQ(back.samples(), d.samples());
  EXPECT_NEAR(back.segments[1].meas[2][17], d.segments[1].meas[2][17], 1e-8);

  auto error_of = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    try {
      read_csv((dir / name).string());
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string header = "time_s,u_cmd,w_cmd,r_cmd,u_meas,w_meas,r_meas\n";
  EXPECT_NE(error_of("nocol.csv", "time_s,u_cmd,w_cmd,r_cmd,u_meas,w_meas\n0,0,0,0,0,0\n")
                .find("no column 'r_meas'"),
            std::string::npos);
  EXPECT_NE(error_of("nan.csv", header + "0,0,0,0,0,0,0\n0.1,0,abc,0,0,0,0\n")
                .find("line 3, column 'w_cmd': 'abc' is not a number"),
            std::string::npos);
  EXPECT_NE(error_of("inf.csv", header + "0,0,0,0,0,0,inf\n").find("is not finite"),
            std::string::npos);
  EXPECT_NE(error_of("back.csv", header + "0,0,0,0,0,0,0\n0.2,0,0,0,0,0,0\n0.1,0,0,0,0,0,0\n")
                .find("line 4: time_s 0.1 does not increase"),
            std::string::npos);
  EXPECT_NE(error_of("short.csv", header + "0,0,0,0,0,0,0\n0.2,0,0\n").find("missing"),
            std::string::npos);
  EXPECT_NE(error_of("empty.csv", "").find("is empty"), std::string::npos);
  EXPECT_THROW(read_csv((dir / "absent.csv").string()), std::runtime_error);
  // A constant command cannot be identified.
  SysidData flat = d;
  for (Segment& s : flat.segments) std::fill(s.cmd[0].begin(), s.cmd[0].end(), 0.3);
  try {
    fit_axis(flat, 0, FitOptions{});
    ADD_FAILURE() << "a constant command was fitted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("one constant value"), std::string::npos);
  }
  fs::remove_all(dir);
}

TEST(Sysid, ParamsYamlIsWhatTheSimulatorReads) {
  const fs::path dir = temp_dir("yaml");
  sim::FirstOrderParams truth;
  truth.u = {0.9, 0.3, 0.1, 1000.0};
  const SysidResult r = fit(synthetic(truth, 0.01, 100.0, 5), FitOptions{});
  write_params_yaml(r, (dir / "params.yaml").string());
  const sim::FirstOrderParams back = sim::read_first_order_params((dir / "params.yaml").string());
  EXPECT_DOUBLE_EQ(back.u.gain, r.axes[0].params.gain);
  EXPECT_DOUBLE_EQ(back.r.dead_time_s, r.axes[2].params.dead_time_s);
  auto error_of = [&](const std::string& text) {
    std::ofstream(dir / "bad.yaml") << text;
    try {
      sim::read_first_order_params((dir / "bad.yaml").string());
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string axis = "{gain: 1, time_constant_s: 0.2, dead_time_s: 0, saturation: 5}";
  EXPECT_NE(error_of("u: " + axis + "\nw: " + axis + "\n").find("r is missing"), std::string::npos);
  EXPECT_NE(error_of("u: " + axis + "\nw: " + axis +
                     "\nr: {gain: 1, time_constant_s: 0.2, dead_time_s: 3, saturation: 5}\n")
                .find("r.dead_time_s = 3.000000 is out of range"),
            std::string::npos);
  EXPECT_NE(
      error_of("u: " + axis + "\nw: " + axis + "\nr: {gain: x}\n").find("r.gain is not a number"),
      std::string::npos);
  EXPECT_THROW(sim::read_first_order_params((dir / "none.yaml").string()), std::runtime_error);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace navrl::sysid
