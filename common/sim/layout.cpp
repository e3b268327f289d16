#include "sim/layout.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <optional>
#include <stdexcept>

namespace navrl::sim {
namespace {

namespace fs = std::filesystem;

constexpr double kPi = 3.14159265358979323846;

// Curriculum table of layout.h (thesis tables 7.1/7.2, DESIGN.md §4).
struct LevelSpec {
  int obstacles;
  double size_x_m, size_y_m;
  int max_steps;
};
constexpr std::array<LevelSpec, kNumLevels> kLevels = {{{0, 16, 8, 100},
                                                        {0, 16, 8, 100},
                                                        {1, 16, 8, 100},
                                                        {3, 20, 10, 160},
                                                        {5, 20, 10, 160},
                                                        {9, 20, 10, 160},
                                                        {15, 24, 12, 200},
                                                        {25, 30, 15, 250}}};

constexpr double kHeight_m = 3.0;               // DESIGN.md §4 height bound
constexpr double kLevel0HalfArea_m = 3.0;       // thesis §6.2.3: x, y in [-3, 3]
constexpr double kLevel0MinSeparation_m = 1.0;  // a goal on top of the spawn teaches nothing
constexpr double kLevel2JitterX_m = 0.25;       // "obstacle in the middle", not always exactly
constexpr double kLevel2JitterY_m = 0.3;        // off the straight spawn-goal line
// Candidates closer than this to an earlier centre are re-drawn, so two obstacles never sit
// on top of each other; after kMaxPlacementTries the last candidate is kept so the obstacle
// count is always exact (it rarely matters: 25 obstacles in 18 x 14 m hardly ever collide).
constexpr double kMinCentreSpacing_m = 0.6;
constexpr int kMaxPlacementTries = 100;
// Walls (CurriculumParams::wall_fraction).
constexpr int kWallMinLevel = 3;
constexpr int kWallObstacles = 4;          // random obstacles a wall stands in for
constexpr double kWallPieceWidth_m = 2.0;  // a fence's and a U-arch's width at scale 1
constexpr double kWallGapMin_m = 1.4;      // 0.5 m body, 0.2 m margin each side, room
constexpr double kWallGapMax_m = 2.6;
constexpr double kWallClear_m = 1.0;  // other obstacles' centres from the wall's line

constexpr std::array<AssetType, 6> kProceduralAssets = {AssetType::kFence, AssetType::kPineTree,
                                                        AssetType::kUArch, AssetType::kChair,
                                                        AssetType::kStone, AssetType::kPyramid};

double uniform(std::mt19937_64& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

void check_params(const CurriculumParams& p, const LevelSpec& spec) {
  auto require = [](bool ok, const std::string& what) {
    if (!ok) throw std::invalid_argument("CurriculumParams: " + what);
  };
  require(
      0 <= p.spawn_z_min_m && p.spawn_z_min_m <= p.spawn_z_max_m && p.spawn_z_max_m <= kHeight_m,
      "need 0 <= spawn_z_min_m <= spawn_z_max_m <= 3");
  require(p.end_zone_m >= 0 && p.end_zone_m <= 0.5 * spec.size_x_m,
          "end_zone_m must be in [0, X/2]");
  require(p.spawn_inset_m >= 0 && p.spawn_inset_m < 0.5 * spec.size_x_m,
          "spawn_inset_m must be in [0, X/2)");
  require(p.wall_margin_m >= 0 && p.wall_margin_m < 0.5 * spec.size_y_m,
          "wall_margin_m must be in [0, Y/2)");
  require(p.scale_min > 0 && p.scale_min <= p.scale_max, "need 0 < scale_min <= scale_max");
  require(p.wall_fraction >= 0 && p.wall_fraction <= 1, "wall_fraction must be in [0, 1]");
  // The widest opening must still fit between the two distances.
  const double to_side_max_m = 0.5 * (spec.size_y_m - kWallGapMax_m);
  if (!(p.wall_opening_to_side_m >= 0 && p.wall_opening_to_side_m <= to_side_max_m)) {
    char what[160];
    std::snprintf(what, sizeof what,
                  "wall_opening_to_side_m must be in [0, %g] (half of the %g m width less the "
                  "%g m widest gap), got %g",
                  to_side_max_m, spec.size_y_m, kWallGapMax_m, p.wall_opening_to_side_m);
    require(false, what);
  }
  require(p.wall_opening_off_line_m >= 0, "wall_opening_off_line_m must be >= 0");
}

ObstacleSpec random_obstacle(std::mt19937_64& rng, const CurriculumParams& p) {
  ObstacleSpec o;
  o.type = kProceduralAssets[std::uniform_int_distribution<std::size_t>(
      0, kProceduralAssets.size() - 1)(rng)];
  o.yaw_rad = uniform(rng, -kPi, kPi);
  // One factor for all axes keeps the assets' proportions (a squashed chair is not a chair).
  o.scale = Eigen::Vector3d::Constant(uniform(rng, p.scale_min, p.scale_max));
  return o;
}

// ---- YAML ---------------------------------------------------------------------------------

// Reads one layout file; every error names the file and the key path ("obstacles[2].scale").
class LayoutReader {
 public:
  explicit LayoutReader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& what,
                         const YAML::Node* node = nullptr) const {
    std::string where;
    if (node && node->Mark().line >= 0)
      where = " (line " + std::to_string(node->Mark().line + 1) + ")";
    throw std::runtime_error("layout file '" + file_ + "': key '" + key + "'" + where + ": " +
                             what);
  }

  void check_keys(const YAML::Node& map, const std::string& prefix,
                  std::initializer_list<const char*> allowed) const {
    for (const auto& kv : map) {
      const std::string key = kv.first.Scalar();
      if (std::none_of(allowed.begin(), allowed.end(), [&](const char* a) { return key == a; })) {
        std::string list;
        for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
        fail(prefix + key, "unknown key; allowed keys here: " + list, &kv.first);
      }
    }
  }

  YAML::Node required(const YAML::Node& map, const char* key, const std::string& prefix) const {
    const YAML::Node n = map[key];
    if (!n) fail(prefix + key, "missing required key", &map);
    return n;
  }

  double number(const YAML::Node& n, const std::string& key) const {
    double v = 0;
    if (!n.IsScalar() || !YAML::convert<double>::decode(n, v) || !std::isfinite(v)) {
      fail(key, "expected a finite number, got " + describe(n), &n);
    }
    return v;
  }

  int integer(const YAML::Node& n, const std::string& key) const {
    int v = 0;
    if (!n.IsScalar() || !YAML::convert<int>::decode(n, v)) {
      fail(key, "expected an integer, got " + describe(n), &n);
    }
    return v;
  }

  std::string string(const YAML::Node& n, const std::string& key) const {
    if (!n.IsScalar()) fail(key, "expected a string, got " + describe(n), &n);
    return n.Scalar();
  }

  // A flow list of `min_size`..`max_size` numbers.
  std::vector<double> numbers(const YAML::Node& n, const std::string& key, std::size_t min_size,
                              std::size_t max_size) const {
    const std::string expected = min_size == max_size
                                     ? "a list of " + std::to_string(min_size) + " numbers"
                                     : "a list of " + std::to_string(min_size) + " or " +
                                           std::to_string(max_size) + " numbers";
    if (!n.IsSequence() || n.size() < min_size || n.size() > max_size) {
      fail(key, "expected " + expected + ", got " + describe(n), &n);
    }
    std::vector<double> out;
    for (std::size_t i = 0; i < n.size(); ++i) {
      out.push_back(number(n[i], key + "[" + std::to_string(i) + "]"));
    }
    return out;
  }

 private:
  static std::string describe(const YAML::Node& n) {
    if (n.IsNull()) return "nothing";
    if (n.IsSequence()) return "a list of " + std::to_string(n.size());
    if (n.IsMap()) return "a mapping";
    return "'" + n.Scalar() + "'";
  }

  std::string file_;
};

// Shortest text that reads back to the same double, so save -> load is exact.
std::string fmt(double v) {
  char buf[64];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, end);
}

std::string fmt(const Eigen::Vector3d& v, int n = 3) {
  std::string s = "[";
  for (int i = 0; i < n; ++i) s += (i ? ", " : "") + fmt(v[i]);
  return s + "]";
}

// Checks the values of a layout (after load, before save) so that a file that loads is one an
// env can run: positive sizes, spawn/goal/obstacles inside the enclosure.
void validate(const WorldLayout& l, const std::string& context) {
  auto fail = [&](const std::string& key, const std::string& value, const std::string& allowed) {
    throw std::runtime_error(context + ": key '" + key + "': value " + value + "; " + allowed);
  };
  if (!(l.size_x_m > 0 && l.size_y_m > 0 && std::isfinite(l.size_x_m) &&
        std::isfinite(l.size_y_m))) {
    fail("size", "[" + fmt(l.size_x_m) + ", " + fmt(l.size_y_m) + "]", "both must be > 0");
  }
  if (!(l.height_m > 0 && std::isfinite(l.height_m))) {
    fail("height", fmt(l.height_m), "must be > 0");
  }
  if (l.max_steps < 1) fail("max_steps", std::to_string(l.max_steps), "must be >= 1");
  const double hx = 0.5 * l.size_x_m, hy = 0.5 * l.size_y_m;
  auto check_inside = [&](const std::string& key, const Eigen::Vector3d& p) {
    if (p.allFinite() && std::abs(p.x()) <= hx && std::abs(p.y()) <= hy && p.z() >= 0 &&
        p.z() <= l.height_m) {
      return;
    }
    fail(key, fmt(p),
         "must lie inside the enclosure x in [" + fmt(-hx) + ", " + fmt(hx) + "], y in [" +
             fmt(-hy) + ", " + fmt(hy) + "], z in [0, " + fmt(l.height_m) + "]");
  };
  check_inside("spawn.position", l.p_WB_spawn);
  if (!std::isfinite(l.spawn_yaw_rad)) fail("spawn.yaw", fmt(l.spawn_yaw_rad), "must be finite");
  check_inside("goal", l.p_WG);
  for (std::size_t i = 0; i < l.obstacles.size(); ++i) {
    const ObstacleSpec& o = l.obstacles[i];
    const std::string key = "obstacles[" + std::to_string(i) + "]";
    check_inside(key + ".position", o.p_WO);
    if (!std::isfinite(o.yaw_rad)) fail(key + ".yaw", fmt(o.yaw_rad), "must be finite");
    if (!o.scale.allFinite() || (o.scale.array() <= 0).any()) {
      fail(key + ".scale", fmt(o.scale), "factors must be > 0");
    }
    if ((o.type == AssetType::kMesh) == o.mesh_path.empty()) {
      fail(key + ".file", "'" + o.mesh_path + "'",
           "required for type 'mesh' and only allowed for it");
    }
  }
}

std::string quoted_if_needed(const std::string& s) {
  YAML::Emitter e;
  e << s;
  return e.c_str();
}

}  // namespace

const char* obstacle_height_name(ObstacleHeight h) {
  return h == ObstacleHeight::kAsset ? "asset" : "ceiling";
}

ObstacleHeight obstacle_height_from_name(const std::string& name) {
  if (name == "asset") return ObstacleHeight::kAsset;
  if (name == "ceiling") return ObstacleHeight::kCeiling;
  throw std::invalid_argument("unknown obstacle height '" + name + "'; allowed: asset, ceiling");
}

TriangleMesh ObstacleSpec::mesh_W(double min_top_m) const {
  TriangleMesh m_O;
  if (type == AssetType::kMesh) {
    if (!scale.allFinite() || (scale.array() <= 0.0).any()) {
      throw std::invalid_argument("ObstacleSpec: scale must be positive and finite");
    }
    const Eigen::Matrix3f S = scale.cast<float>().asDiagonal();
    m_O = load_obj(mesh_path).transformed(S, Eigen::Vector3f::Zero());
  } else {
    m_O = make_asset_mesh(type, scale);
  }
  const Eigen::Matrix3f R_WO = yaw_rotation(yaw_rad).toRotationMatrix().cast<float>();
  TriangleMesh m_W = m_O.transformed(R_WO, p_WO.cast<float>());
  const double base_m = p_WO.z();
  const double top_m = m_W.vertices.empty() ? base_m : m_W.bounds().max().z();
  if (min_top_m > 0 && top_m > base_m && top_m < min_top_m) {
    // Stretching about the base keeps the footprint and the ground contact; a shape that
    // thins with height (pyramid, tree) still thins, only more slowly.
    const float k = static_cast<float>((min_top_m - base_m) / (top_m - base_m));
    const float z0 = static_cast<float>(base_m);
    for (Eigen::Vector3f& v : m_W.vertices) v.z() = z0 + k * (v.z() - z0);
  }
  return m_W;
}

namespace {

// Fences at x (yaw 0: each spans y +-1 m) covering y in [a, b] without a hole, overlapping
// where b - a is not a multiple of 2 m. A run shorter than one fence sticks out beyond the
// side wall (a when `outer_is_a`, else b), never into the opening.
void add_fence_run(std::vector<ObstacleSpec>& out, double x, double a, double b, bool outer_is_a) {
  const double length = b - a;
  if (length <= 0) return;
  const int n = static_cast<int>(std::ceil(length / kWallPieceWidth_m - 1e-9));
  const double half = 0.5 * kWallPieceWidth_m;
  for (int k = 0; k < n; ++k) {
    ObstacleSpec f;
    f.type = AssetType::kFence;
    f.yaw_rad = 0;
    f.scale = Eigen::Vector3d::Ones();
    const double y = n == 1 ? (outer_is_a ? b - half : a + half)
                            : a + half + k * (length - kWallPieceWidth_m) / (n - 1);
    f.p_WO = {x, y, 0};
    out.push_back(f);
  }
}

// A wall across the enclosure at a random x in [-band, band], with one opening; returns its x.
double add_wall(WorldLayout& l, std::mt19937_64& rng, double band, double to_side_m,
                double off_line_m) {
  const double hy = 0.5 * l.size_y_m;
  const double x = uniform(rng, -band + kWallClear_m, band - kWallClear_m);
  const bool door = uniform(rng, 0, 1) < 0.5;
  const double width = door ? kWallPieceWidth_m : uniform(rng, kWallGapMin_m, kWallGapMax_m);
  const double reach = hy - 0.5 * width - to_side_m;
  double y = 0;
  if (off_line_m <= 0) {
    y = uniform(rng, -reach, reach);
  } else {
    // The opening's centre keeps off_line + width/2 from the line's crossing y_line: uniform
    // over what is left of [-reach, reach] on both sides, one draw as above.
    const double t = (x - l.p_WB_spawn.x()) / (l.p_WG.x() - l.p_WB_spawn.x());
    const double y_line = l.p_WB_spawn.y() + t * (l.p_WG.y() - l.p_WB_spawn.y());
    const double keep = off_line_m + 0.5 * width;
    const double below = std::max(0.0, (y_line - keep) - (-reach));  // room on the -y side
    const double above = std::max(0.0, reach - (y_line + keep));     // and on the +y side
    const double u = uniform(rng, 0, 1);
    if (below + above <= 0) {
      y = y_line >= 0 ? -reach : reach;  // no room: the end farther from the line
    } else {
      const double s = u * (below + above);
      y = s < below ? -reach + s : y_line + keep + (s - below);
    }
  }
  add_fence_run(l.obstacles, x, -hy, y - 0.5 * width, true);
  add_fence_run(l.obstacles, x, y + 0.5 * width, hy, false);
  if (door) {
    ObstacleSpec arch;
    arch.type = AssetType::kUArch;
    arch.yaw_rad = 0;
    arch.scale = Eigen::Vector3d::Ones();
    arch.p_WO = {x, y, 0};
    l.obstacles.push_back(arch);
  }
  return x;
}

}  // namespace

WorldLayout generate_level(int level, std::mt19937_64& rng, const CurriculumParams& params) {
  if (level < 0 || level >= kNumLevels) {
    throw std::invalid_argument("generate_level: level must be in 0-" +
                                std::to_string(kNumLevels - 1) + ", got " + std::to_string(level));
  }
  const LevelSpec& spec = kLevels[level];
  check_params(params, spec);
  WorldLayout l;
  l.name = "level" + std::to_string(level);
  l.level = level;
  l.size_x_m = spec.size_x_m;
  l.size_y_m = spec.size_y_m;
  l.height_m = kHeight_m;
  l.max_steps = spec.max_steps;
  l.obstacle_height = params.obstacle_height[static_cast<std::size_t>(level)];
  const double zmin = params.spawn_z_min_m, zmax = params.spawn_z_max_m;

  if (level == 0) {
    // Thesis §6.2.3 pretraining: spawn and goal anywhere near the centre, any heading.
    const double a = kLevel0HalfArea_m;
    do {
      l.p_WB_spawn = {uniform(rng, -a, a), uniform(rng, -a, a), uniform(rng, zmin, zmax)};
      l.p_WG = {uniform(rng, -a, a), uniform(rng, -a, a), uniform(rng, zmin, zmax)};
    } while ((l.p_WG - l.p_WB_spawn).norm() < kLevel0MinSeparation_m);
    l.spawn_yaw_rad = uniform(rng, -kPi, kPi);
    return l;
  }

  const double hx = 0.5 * spec.size_x_m;
  const double y_max = 0.5 * spec.size_y_m - params.wall_margin_m;
  l.p_WB_spawn = {-hx + params.spawn_inset_m, uniform(rng, -y_max, y_max),
                  uniform(rng, zmin, zmax)};
  l.p_WG = {hx - params.spawn_inset_m, uniform(rng, -y_max, y_max), uniform(rng, zmin, zmax)};
  l.spawn_yaw_rad = 0;  // facing +x, down the corridor

  if (level == 2) {
    ObstacleSpec o = random_obstacle(rng, params);
    const double x = uniform(rng, -kLevel2JitterX_m, kLevel2JitterX_m);
    // Where the straight spawn-goal line crosses the obstacle's x, so the obstacle blocks it.
    const double t = (x - l.p_WB_spawn.x()) / (l.p_WG.x() - l.p_WB_spawn.x());
    const double y_line = l.p_WB_spawn.y() + t * (l.p_WG.y() - l.p_WB_spawn.y());
    const double y =
        std::clamp(y_line + uniform(rng, -kLevel2JitterY_m, kLevel2JitterY_m), -y_max, y_max);
    o.p_WO = {x, y, 0};
    l.obstacles.push_back(o);
    return l;
  }

  const double band = hx - params.end_zone_m;
  int obstacles = spec.obstacles;
  std::optional<double> wall_x;
  // Drawn only when walls are on, so runs without them keep their random streams.
  if (level >= kWallMinLevel && params.wall_fraction > 0 &&
      uniform(rng, 0, 1) < params.wall_fraction) {
    wall_x = add_wall(l, rng, band, params.wall_opening_to_side_m, params.wall_opening_off_line_m);
    obstacles = std::max(0, obstacles - kWallObstacles);
  }
  for (int k = 0; k < obstacles; ++k) {
    ObstacleSpec o = random_obstacle(rng, params);
    for (int attempt = 0; attempt < kMaxPlacementTries; ++attempt) {
      o.p_WO = {uniform(rng, -band, band), uniform(rng, -y_max, y_max), 0};
      const bool clear =
          (!wall_x || std::abs(o.p_WO.x() - *wall_x) >= kWallClear_m) &&
          std::all_of(l.obstacles.begin(), l.obstacles.end(), [&](const ObstacleSpec& other) {
            return (other.p_WO - o.p_WO).head<2>().norm() >= kMinCentreSpacing_m;
          });
      if (clear) break;
    }
    l.obstacles.push_back(o);
  }
  return l;
}

WorldLayout mirror_layout(const WorldLayout& layout) {
  WorldLayout m = layout;
  m.name = layout.name + "-mirrored";
  m.p_WB_spawn.y() = -layout.p_WB_spawn.y();
  m.p_WG.y() = -layout.p_WG.y();
  m.spawn_yaw_rad = -layout.spawn_yaw_rad;
  for (ObstacleSpec& o : m.obstacles) {
    o.p_WO.y() = -o.p_WO.y();
    o.yaw_rad = -o.yaw_rad;
  }
  return m;
}

WorldLayout load_layout(const std::string& path) {
  YAML::Node loaded;
  try {
    loaded = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw std::runtime_error("cannot open layout file '" + path + "'");
  } catch (const YAML::Exception& e) {
    throw std::runtime_error("layout file '" + path + "' is not valid YAML: " + e.what());
  }
  // Only const lookups: yaml-cpp's non-const operator[] would add the keys it looks for.
  const YAML::Node& root = loaded;
  const LayoutReader r(path);
  if (!root.IsMap()) {
    throw std::runtime_error("layout file '" + path + "': the top level must be a mapping");
  }
  r.check_keys(
      root, "",
      {"name", "size", "height", "max_steps", "obstacle_height", "spawn", "goal", "obstacles"});

  WorldLayout l;
  l.level = -1;
  l.name = root["name"] ? r.string(root["name"], "name") : fs::path(path).stem().string();
  const std::vector<double> size = r.numbers(r.required(root, "size", ""), "size", 2, 2);
  l.size_x_m = size[0];
  l.size_y_m = size[1];
  l.height_m = root["height"] ? r.number(root["height"], "height") : kHeight_m;
  l.max_steps = r.integer(r.required(root, "max_steps", ""), "max_steps");
  if (const YAML::Node h = root["obstacle_height"]) {
    try {
      l.obstacle_height = obstacle_height_from_name(r.string(h, "obstacle_height"));
    } catch (const std::invalid_argument& e) {
      r.fail("obstacle_height", e.what(), &h);
    }
  }

  const YAML::Node spawn = r.required(root, "spawn", "");
  if (!spawn.IsMap()) r.fail("spawn", "expected a mapping {position: [x, y, z], yaw: rad}", &spawn);
  r.check_keys(spawn, "spawn.", {"position", "yaw"});
  const std::vector<double> ps =
      r.numbers(r.required(spawn, "position", "spawn."), "spawn.position", 3, 3);
  l.p_WB_spawn = {ps[0], ps[1], ps[2]};
  l.spawn_yaw_rad = spawn["yaw"] ? r.number(spawn["yaw"], "spawn.yaw") : 0.0;
  const std::vector<double> pg = r.numbers(r.required(root, "goal", ""), "goal", 3, 3);
  l.p_WG = {pg[0], pg[1], pg[2]};

  const fs::path yaml_dir = fs::path(path).parent_path();
  if (const YAML::Node obstacles = root["obstacles"]) {
    if (!obstacles.IsSequence() && !obstacles.IsNull()) {
      r.fail("obstacles", "expected a list of obstacles", &obstacles);
    }
    for (std::size_t i = 0; i < obstacles.size(); ++i) {
      const YAML::Node n = obstacles[i];
      const std::string key = "obstacles[" + std::to_string(i) + "]";
      if (!n.IsMap()) r.fail(key, "expected a mapping {type, position, yaw, scale}", &n);
      r.check_keys(n, key + ".", {"type", "file", "position", "yaw", "scale"});
      ObstacleSpec o;
      const YAML::Node type = r.required(n, "type", key + ".");
      try {
        o.type = asset_from_name(r.string(type, key + ".type"));
      } catch (const std::invalid_argument& e) {
        r.fail(key + ".type", e.what(), &type);
      }
      if (n["file"]) {
        const YAML::Node file_node = n["file"];
        if (o.type != AssetType::kMesh) {
          r.fail(key + ".file", "only allowed for type 'mesh'", &file_node);
        }
        const fs::path file = r.string(file_node, key + ".file");
        // Relative to the YAML file, so a layout and its meshes move together.
        o.mesh_path = (file.is_relative() ? yaml_dir / file : file).lexically_normal().string();
        if (!fs::exists(o.mesh_path)) {
          r.fail(key + ".file", "mesh file '" + o.mesh_path + "' does not exist", &file_node);
        }
      }
      const std::vector<double> p =
          r.numbers(r.required(n, "position", key + "."), key + ".position", 2, 3);
      o.p_WO = {p[0], p[1], p.size() == 3 ? p[2] : 0.0};
      o.yaw_rad = n["yaw"] ? r.number(n["yaw"], key + ".yaw") : 0.0;
      if (const YAML::Node s = n["scale"]) {
        if (s.IsScalar()) {
          o.scale = Eigen::Vector3d::Constant(r.number(s, key + ".scale"));
        } else {
          const std::vector<double> v = r.numbers(s, key + ".scale", 3, 3);
          o.scale = {v[0], v[1], v[2]};
        }
      }
      l.obstacles.push_back(o);
    }
  }
  validate(l, "layout file '" + path + "'");
  return l;
}

void save_layout(const WorldLayout& layout, const std::string& path) {
  validate(layout, "cannot save layout to '" + path + "'");
  const fs::path out_dir = fs::absolute(fs::path(path)).parent_path();
  std::string text = "# navrl world layout (format: common/sim/layout.h)\n";
  text += "name: " + quoted_if_needed(layout.name) + "\n";
  text += "size: [" + fmt(layout.size_x_m) + ", " + fmt(layout.size_y_m) + "]\n";
  text += "height: " + fmt(layout.height_m) + "\n";
  text += "max_steps: " + std::to_string(layout.max_steps) + "\n";
  text += "obstacle_height: " + std::string(obstacle_height_name(layout.obstacle_height)) + "\n";
  text +=
      "spawn: {position: " + fmt(layout.p_WB_spawn) + ", yaw: " + fmt(layout.spawn_yaw_rad) + "}\n";
  text += "goal: " + fmt(layout.p_WG) + "\n";
  text += layout.obstacles.empty() ? "obstacles: []\n" : "obstacles:\n";
  for (const ObstacleSpec& o : layout.obstacles) {
    text += "  - {type: " + std::string(asset_name(o.type));
    if (o.type == AssetType::kMesh) {
      // Written relative to the new file when the mesh lies below it, as load resolves it.
      const fs::path mesh = fs::absolute(fs::path(o.mesh_path)).lexically_normal();
      const fs::path rel = mesh.lexically_relative(out_dir.lexically_normal());
      const bool below = !rel.empty() && *rel.begin() != "..";
      text += ", file: " + quoted_if_needed(below ? rel.string() : mesh.string());
    }
    text += ", position: " + fmt(o.p_WO, o.p_WO.z() == 0 ? 2 : 3);
    text += ", yaw: " + fmt(o.yaw_rad) + ", scale: " + fmt(o.scale) + "}\n";
  }
  std::ofstream out(path);
  if (!(out << text) || !(out.flush())) {
    throw std::runtime_error("cannot write layout file '" + path + "'");
  }
}

WorldLayout load_named_layout(const std::string& name, const std::string& envs_dir) {
  const fs::path file = fs::path(envs_dir) / (name + ".yaml");
  if (!fs::exists(file)) {
    std::vector<std::string> names;
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(envs_dir, ec)) {
      if (entry.path().extension() == ".yaml") names.push_back(entry.path().stem().string());
    }
    std::sort(names.begin(), names.end());
    std::string list;
    for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
    throw std::runtime_error("no layout named '" + name + "' in '" + envs_dir +
                             "'; available: " + (list.empty() ? "(none)" : list));
  }
  return load_layout(file.string());
}

}  // namespace navrl::sim
