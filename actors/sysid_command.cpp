#include "actors/sysid_command.h"

#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>

#include "actors/env.h"
#include "plot/plot.h"
#include "sysid/sysid.h"

namespace navrl::actors {
namespace {

namespace fs = std::filesystem;

struct SysidOptions {
  std::string input;   // .db3 experience log or .csv
  std::string output;  // params.yaml
  std::string excite;  // rigid_body | kinematic | first_order: fly the simulator instead
  double duration_s = 600;
  std::uint64_t seed = 1;
  std::string csv_out;
  std::string plot;
  sysid::FitOptions fit;
};

// The first `seconds` of the longest segment: measured, the fitted model run free from the
// segment's start (not window by window), and the command.
cv::Mat response_plot(const sysid::SysidData& data, const sysid::SysidResult& r, int axis,
                      double seconds) {
  const sysid::Segment* longest = &data.segments.front();
  for (const sysid::Segment& s : data.segments)
    if (s.size() > longest->size()) longest = &s;
  const sysid::Segment& s = *longest;
  const auto a = static_cast<std::size_t>(axis);
  const sim::FirstOrderAxis& f = r.axes[a].params;
  const double p[4] = {f.gain, f.time_constant_s, f.dead_time_s, f.saturation};
  const sim::CommandHold hold{s.t.data(), s.cmd[a].data(), static_cast<int>(s.size()),
                              s.before[axis]};
  plot::Series meas{"measured", {}, {}}, model{"first-order model (free run)", {}, {}},
      cmd{"command", {}, {}};
  double y = s.meas[a][0];
  for (std::size_t k = 0; k < s.size() && s.t[k] - s.t[0] <= seconds; ++k) {
    if (k > 0) y = sim::first_order_advance(y, p, hold, s.t[k - 1], s.t[k]);
    const double t = s.t[k] - s.t[0];
    meas.x.push_back(t);
    meas.y.push_back(s.meas[a][k]);
    model.x.push_back(t);
    model.y.push_back(y);
    cmd.x.push_back(t);
    cmd.y.push_back(s.cmd[a][k]);
  }
  const char* unit[3] = {"u [m/s]", "w [m/s]", "r [rad/s]"};
  return plot::line_plot(std::string(unit[axis]) + ": measured vs fitted", "time [s]",
                         {cmd, meas, model}, 900, 300);
}

int run_sysid(const Config& cfg, const SysidOptions& o) {
  sysid::SysidData data;
  const EnvParams env = make_env_params(cfg.sim);
  if (!o.excite.empty()) {
    if (!o.input.empty()) throw std::runtime_error("sysid: give an INPUT or --excite, not both");
    Config c = cfg;
    c.sim.dynamics = o.excite;
    const EnvParams e = make_env_params(c.sim);
    sysid::ExciteOptions x;
    x.duration_s = o.duration_s;
    x.seed = o.seed;
    data = sysid::excite(e.quad, e.gains, e.physics, e.action_scale, x);
    data.source = "navrl sysid --excite " + o.excite + " --duration " +
                  std::to_string(static_cast<int>(o.duration_s)) + " --seed " +
                  std::to_string(o.seed);
  } else if (o.input.empty()) {
    throw std::runtime_error("sysid: give an INPUT (.db3 experience log or .csv) or --excite MODE");
  } else if (fs::path(o.input).extension() == ".csv") {
    data = sysid::read_csv(o.input);
  } else {
    data = sysid::read_experience_log(o.input, env.action_scale, env.physics.step_s());
  }
  if (!o.csv_out.empty()) sysid::write_csv(data, o.csv_out);
  std::cerr << "sysid: " << data.samples() << " samples in " << data.segments.size()
            << " segments from " << data.source << "\n";
  sysid::SysidResult r;
  r.source = data.source;
  for (int a = 0; a < sysid::kAxes; ++a) {
    r.axes[static_cast<std::size_t>(a)] = sysid::fit_axis(data, a, o.fit);
    const sysid::AxisFit& f = r.axes[static_cast<std::size_t>(a)];
    std::cerr << "sysid: axis " << sysid::kAxisNames[a] << " fitted in " << std::fixed
              << std::setprecision(2) << f.seconds << " s (" << f.iterations << " iterations, "
              << f.windows << " windows)\n";
  }
  sysid::write_params_yaml(r, o.output);
  std::cout << std::left << std::setw(6) << "axis" << std::right << std::setw(16) << "gain"
            << std::setw(20) << "time const [s]" << std::setw(20) << "dead time [s]"
            << std::setw(14) << "saturation" << std::setw(10) << "rmse" << std::setw(12)
            << "rmse hold" << std::setw(9) << "samples"
            << "\n";
  for (int a = 0; a < sysid::kAxes; ++a) {
    const sysid::AxisFit& f = r.axes[static_cast<std::size_t>(a)];
    auto pm = [](double v, double sd) {
      std::ostringstream os;
      os << std::fixed << std::setprecision(4) << v << " ± " << sd;
      return os.str();
    };
    std::ostringstream sat;
    if (f.saturation_reached) {
      sat << std::fixed << std::setprecision(3) << f.params.saturation;
    } else {
      sat << "not reached";
    }
    std::cout << std::left << std::setw(6) << sysid::kAxisNames[a] << std::right << std::setw(18)
              << pm(f.params.gain, f.stddev[0]) << std::setw(22)
              << pm(f.params.time_constant_s, f.stddev[1]) << std::setw(22)
              << pm(f.params.dead_time_s, f.stddev[2]) << std::setw(14) << sat.str()
              << std::setw(10) << std::setprecision(4) << f.rmse << std::setw(12) << f.rmse_hold
              << std::setw(9) << f.samples << "\n";
  }
  const std::string png =
      o.plot.empty() ? fs::path(o.output).replace_extension(".png").string() : o.plot;
  std::vector<std::vector<cv::Mat>> rows;
  for (int a = 0; a < sysid::kAxes; ++a) rows.push_back({response_plot(data, r, a, 20.0)});
  plot::write_png(png, plot::grid(rows));
  std::cout << "sysid: parameters in " << o.output << " (fly them with sim.dynamics=first_order "
            << "sim.first_order_params=" << o.output << "); response plot in " << png << "\n";
  return 0;
}

}  // namespace

void register_sysid_command(cli::CommandRegistry& registry) {
  auto o = std::make_shared<SysidOptions>();
  CLI::App& cmd = registry.add(
      nullptr, "sysid",
      "fit the closed-loop first-order response per axis (gain, time constant, dead time, "
      "saturation) to a flight log with Ceres",
      [o](const Config& cfg) { return run_sysid(cfg, *o); });
  cmd.add_option("input", o->input,
                 "an experience log (.db3, navrl record) or a CSV flight log (README, System "
                 "identification)");
  cmd.add_option("--output,-o", o->output, "params.yaml to write")->required();
  cmd.add_option("--excite", o->excite,
                 "fly an excitation flight of this simulator mode instead of reading a log")
      ->check(CLI::IsMember({"rigid_body", "kinematic", "first_order"}));
  cmd.add_option("--duration", o->duration_s, "excitation flight length [s]")
      ->check(CLI::Range(5.0, 1e6));
  cmd.add_option("--seed", o->seed, "excitation commands' seed");
  cmd.add_option("--csv-out", o->csv_out, "also write the samples used as CSV");
  cmd.add_option("--plot", o->plot, "response plot PNG (default: OUTPUT with .png)");
  cmd.add_option("--window", o->fit.window_s, "prediction window [s]")
      ->check(CLI::Range(0.05, 1e4));
  cmd.add_option("--huber", o->fit.huber_delta, "Huber loss scale [m/s or rad/s]")
      ->check(CLI::Range(1e-6, 1e3));
}

}  // namespace navrl::actors
