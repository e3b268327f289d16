#include "sim/first_order.h"

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <stdexcept>

namespace navrl::sim {

FirstOrderParams rigid_body_first_order() {
  FirstOrderParams p;
  // navrl sysid --excite rigid_body --duration 300 (20 Hz samples; README, System
  // identification): held-out window RMSE 0.037 m/s, 0.041 m/s, 0.033 rad/s.
  p.u = FirstOrderAxis{1.00, 0.182, 0.129, 1000.0};
  p.w = FirstOrderAxis{1.00, 0.226, 0.030, 1000.0};
  p.r = FirstOrderAxis{1.01, 0.062, 0.031, 1000.0};
  return p;
}

namespace {

double number(const YAML::Node& axis, const std::string& where, const char* key, double lo,
              double hi) {
  const YAML::Node v = axis[key];
  if (!v) throw std::runtime_error(where + "." + key + " is missing");
  double x = 0;
  try {
    x = v.as<double>();
  } catch (const YAML::Exception&) {
    throw std::runtime_error(where + "." + key + " is not a number");
  }
  if (!(x >= lo && x <= hi)) {
    throw std::runtime_error(where + "." + key + " = " + std::to_string(x) +
                             " is out of range; expected [" + std::to_string(lo) + ", " +
                             std::to_string(hi) + "]");
  }
  return x;
}

}  // namespace

FirstOrderParams read_first_order_params(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) {
    throw std::runtime_error("first-order params '" + path + "' does not exist");
  }
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error("first-order params '" + path + "' is not YAML: " + e.what());
  }
  FirstOrderParams p;
  const std::pair<const char*, FirstOrderAxis*> axes[] = {{"u", &p.u}, {"w", &p.w}, {"r", &p.r}};
  for (const auto& [name, axis] : axes) {
    const std::string where = path + ": " + name;
    const YAML::Node n = root[name];
    if (!n || !n.IsMap()) {
      throw std::runtime_error(where +
                               " is missing; expected a map with gain, "
                               "time_constant_s, dead_time_s, saturation");
    }
    axis->gain = number(n, where, "gain", 0.01, 100);
    axis->time_constant_s = number(n, where, "time_constant_s", 1e-3, 100);
    axis->dead_time_s = number(n, where, "dead_time_s", 0, kMaxDeadTime_s);
    axis->saturation = number(n, where, "saturation", 1e-3, 1e3);
  }
  return p;
}

}  // namespace navrl::sim
