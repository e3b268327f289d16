#include "sim/layout.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "sim/scene.h"

#ifndef NAVRL_SOURCE_DIR
#define NAVRL_SOURCE_DIR "/work/main"
#endif

namespace navrl::sim {
namespace {

namespace fs = std::filesystem;

constexpr double kPi = 3.14159265358979323846;
const std::string kEnvsDir = std::string(NAVRL_SOURCE_DIR) + "/deploy/envs";

// ---- helpers ------------------------------------------------------------------------------

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

// A fresh directory per test, so tests never see each other's files.
fs::path test_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const fs::path dir = fs::temp_directory_path() / (std::string("navrl_layout_test_") +
                                                    info->test_suite_name() + "_" + info->name());
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string write_file(const fs::path& path, const std::string& text) {
  std::ofstream(path) << text;
  return path.string();
}

void expect_same_layout(const WorldLayout& a, const WorldLayout& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.level, b.level);
  EXPECT_EQ(a.size_x_m, b.size_x_m);
  EXPECT_EQ(a.size_y_m, b.size_y_m);
  EXPECT_EQ(a.height_m, b.height_m);
  EXPECT_EQ(a.max_steps, b.max_steps);
  EXPECT_EQ(a.p_WB_spawn, b.p_WB_spawn);
  EXPECT_EQ(a.spawn_yaw_rad, b.spawn_yaw_rad);
  EXPECT_EQ(a.p_WG, b.p_WG);
  EXPECT_EQ(a.obstacle_height, b.obstacle_height);
  ASSERT_EQ(a.obstacles.size(), b.obstacles.size());
  for (std::size_t i = 0; i < a.obstacles.size(); ++i) {
    SCOPED_TRACE("obstacle " + std::to_string(i));
    EXPECT_EQ(a.obstacles[i].type, b.obstacles[i].type);
    EXPECT_EQ(a.obstacles[i].mesh_path, b.obstacles[i].mesh_path);
    EXPECT_EQ(a.obstacles[i].p_WO, b.obstacles[i].p_WO);
    EXPECT_EQ(a.obstacles[i].yaw_rad, b.obstacles[i].yaw_rad);
    EXPECT_EQ(a.obstacles[i].scale, b.obstacles[i].scale);
  }
}

bool same_layout(const WorldLayout& a, const WorldLayout& b) {
  if (a.p_WB_spawn != b.p_WB_spawn || a.p_WG != b.p_WG || a.spawn_yaw_rad != b.spawn_yaw_rad ||
      a.obstacles.size() != b.obstacles.size()) {
    return false;
  }
  for (std::size_t i = 0; i < a.obstacles.size(); ++i) {
    const ObstacleSpec &p = a.obstacles[i], &q = b.obstacles[i];
    if (p.type != q.type || p.p_WO != q.p_WO || p.yaw_rad != q.yaw_rad || p.scale != q.scale) {
      return false;
    }
  }
  return true;
}

std::string load_error(const std::string& path) {
  try {
    load_layout(path);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

struct LevelRow {
  int obstacles;
  double size_x_m, size_y_m;
  int max_steps;
};
// The table of layout.h.
const LevelRow kTable[kNumLevels] = {{0, 16, 8, 100},   {0, 16, 8, 100},  {1, 16, 8, 100},
                                     {3, 20, 10, 160},  {5, 20, 10, 160}, {9, 20, 10, 160},
                                     {15, 24, 12, 200}, {25, 30, 15, 250}};

// ---- generate_level ----------------------------------------------------------------------

TEST(GenerateLevel, EveryLevelFollowsItsGeometricRulesOver100Seeds) {
  const CurriculumParams p;
  for (int level = 0; level < kNumLevels; ++level) {
    const LevelRow& row = kTable[level];
    const double hx = 0.5 * row.size_x_m, hy = 0.5 * row.size_y_m;
    const double y_max = hy - p.wall_margin_m;
    const double band = hx - p.end_zone_m;
    for (std::uint64_t seed = 0; seed < 100; ++seed) {
      SCOPED_TRACE("level " + std::to_string(level) + " seed " + std::to_string(seed));
      std::mt19937_64 rng(seed);
      const WorldLayout l = generate_level(level, rng, p);
      ASSERT_EQ(static_cast<int>(l.obstacles.size()), row.obstacles);
      EXPECT_EQ(l.level, level);
      EXPECT_EQ(l.name, "level" + std::to_string(level));
      EXPECT_EQ(l.size_x_m, row.size_x_m);
      EXPECT_EQ(l.size_y_m, row.size_y_m);
      EXPECT_EQ(l.height_m, 3.0);
      EXPECT_EQ(l.max_steps, row.max_steps);
      for (const Eigen::Vector3d& q : {l.p_WB_spawn, l.p_WG}) {
        EXPECT_GE(q.z(), p.spawn_z_min_m);
        EXPECT_LE(q.z(), p.spawn_z_max_m);
      }
      if (level == 0) {
        // Thesis §6.2.3: both in [-3, 3]^2, any heading, at least 1 m apart.
        for (const Eigen::Vector3d& q : {l.p_WB_spawn, l.p_WG}) {
          EXPECT_LE(q.head<2>().cwiseAbs().maxCoeff(), 3.0);
        }
        EXPECT_GE((l.p_WG - l.p_WB_spawn).norm(), 1.0);
        EXPECT_GE(l.spawn_yaw_rad, -kPi);
        EXPECT_LT(l.spawn_yaw_rad, kPi);
        continue;
      }
      EXPECT_DOUBLE_EQ(l.p_WB_spawn.x(), -hx + p.spawn_inset_m);
      EXPECT_DOUBLE_EQ(l.p_WG.x(), hx - p.spawn_inset_m);
      EXPECT_LE(std::abs(l.p_WB_spawn.y()), y_max);
      EXPECT_LE(std::abs(l.p_WG.y()), y_max);
      EXPECT_EQ(l.spawn_yaw_rad, 0.0);
      for (const ObstacleSpec& o : l.obstacles) {
        EXPECT_NE(o.type, AssetType::kMesh);
        EXPECT_LE(std::abs(o.p_WO.x()), band);
        EXPECT_LE(std::abs(o.p_WO.y()), y_max);
        EXPECT_EQ(o.p_WO.z(), 0.0);
        // 3 m of open space ahead of the spawn (thesis §6.2.3).
        EXPECT_GE(o.p_WO.x(), l.p_WB_spawn.x() + 3.0);
        EXPECT_GE(o.yaw_rad, -kPi);
        EXPECT_LT(o.yaw_rad, kPi);
        EXPECT_GE(o.scale.minCoeff(), p.scale_min);
        EXPECT_LE(o.scale.maxCoeff(), p.scale_max);
      }
      if (level == 2) {
        // Between spawn and goal: near x = 0, within 0.3 m of the straight line there.
        const ObstacleSpec& o = l.obstacles[0];
        EXPECT_LE(std::abs(o.p_WO.x()), 0.25);
        const double t = (o.p_WO.x() - l.p_WB_spawn.x()) / (l.p_WG.x() - l.p_WB_spawn.x());
        const double y_line = l.p_WB_spawn.y() + t * (l.p_WG.y() - l.p_WB_spawn.y());
        EXPECT_LE(std::abs(o.p_WO.y() - y_line), 0.3 + 1e-12);
      }
      for (std::size_t i = 0; i < l.obstacles.size(); ++i) {
        for (std::size_t j = 0; j < i; ++j) {
          EXPECT_GE((l.obstacles[i].p_WO - l.obstacles[j].p_WO).norm(), 0.6);
        }
      }
    }
  }
}

TEST(GenerateLevel, SameSeedGivesIdenticalLayouts) {
  for (int level = 0; level < kNumLevels; ++level) {
    std::mt19937_64 a(42), b(42);
    expect_same_layout(generate_level(level, a), generate_level(level, b));
  }
}

TEST(GenerateLevel, DifferentSeedsGiveDifferentLayouts) {
  for (int level = 0; level < kNumLevels; ++level) {
    std::mt19937_64 a(1), b(2);
    EXPECT_FALSE(same_layout(generate_level(level, a), generate_level(level, b))) << level;
  }
}

TEST(GenerateLevel, ConsecutiveDrawsFromOneGeneratorDiffer) {
  std::mt19937_64 rng(7);
  const WorldLayout first = generate_level(5, rng);
  EXPECT_FALSE(same_layout(first, generate_level(5, rng)));
}

TEST(GenerateLevel, EverySixAssetTypeIsDrawn) {
  std::set<AssetType> seen;
  for (std::uint64_t seed = 0; seed < 5; ++seed) {
    std::mt19937_64 rng(seed);
    for (const ObstacleSpec& o : generate_level(7, rng).obstacles) seen.insert(o.type);
  }
  EXPECT_EQ(seen.size(), 6u);
}

TEST(GenerateLevel, LevelOutsideZeroToSevenIsRejected) {
  std::mt19937_64 rng(0);
  EXPECT_THROW(generate_level(-1, rng), std::invalid_argument);
  EXPECT_THROW(generate_level(8, rng), std::invalid_argument);
}

TEST(GenerateLevel, ObstacleHeightFollowsTheLevelTable) {
  CurriculumParams p;
  std::mt19937_64 rng(1);
  EXPECT_EQ(generate_level(3, rng, p).obstacle_height, ObstacleHeight::kCeiling);  // default
  p.obstacle_height[3] = ObstacleHeight::kAsset;
  EXPECT_EQ(generate_level(3, rng, p).obstacle_height, ObstacleHeight::kAsset);
  EXPECT_EQ(generate_level(4, rng, p).obstacle_height, ObstacleHeight::kCeiling);
}

TEST(GenerateLevel, InconsistentParamsAreRejected) {
  std::mt19937_64 rng(0);
  CurriculumParams p;
  p.spawn_z_min_m = 2.5;  // above spawn_z_max_m = 2
  EXPECT_THROW(generate_level(3, rng, p), std::invalid_argument);
  p = {};
  p.scale_min = 0;
  EXPECT_THROW(generate_level(3, rng, p), std::invalid_argument);
  p = {};
  p.wall_margin_m = 6;  // wider than half of Y = 10
  EXPECT_THROW(generate_level(3, rng, p), std::invalid_argument);
  p = {};
  p.wall_fraction = 1.5;
  EXPECT_THROW(generate_level(3, rng, p), std::invalid_argument);
}

// The wall of a world drawn with wall_fraction > 0: the fences and the arch standing at yaw 0
// and scale 1 on one x (none when nothing stands there), sorted by y.
struct Wall {
  double x = 0;
  std::vector<const ObstacleSpec*> pieces;
};
std::optional<Wall> wall_of(const WorldLayout& l) {
  std::map<double, Wall> by_x;
  for (const ObstacleSpec& o : l.obstacles) {
    const bool piece = o.type == AssetType::kFence || o.type == AssetType::kUArch;
    if (piece && o.yaw_rad == 0 && o.scale == Eigen::Vector3d::Ones()) {
      by_x[o.p_WO.x()].x = o.p_WO.x();
      by_x[o.p_WO.x()].pieces.push_back(&o);
    }
  }
  // Random obstacles are never at yaw exactly 0 and scale exactly 1 together with 2 others.
  for (auto& [x, w] : by_x) {
    if (w.pieces.size() >= 3) {
      std::sort(w.pieces.begin(), w.pieces.end(), [](const ObstacleSpec* a, const ObstacleSpec* b) {
        return a->p_WO.y() < b->p_WO.y();
      });
      return w;
    }
  }
  return std::nullopt;
}

// Calls visit(level, seed, world, its wall) for the 250 worlds (levels 3-7, 50 seeds each)
// drawn with `p`; a world without a wall is a failure.
template <class Visit>
void for_each_wall_world(const CurriculumParams& p, Visit visit) {
  for (int level = 3; level < kNumLevels; ++level) {
    for (std::uint64_t seed = 0; seed < 50; ++seed) {
      SCOPED_TRACE("level " + std::to_string(level) + " seed " + std::to_string(seed));
      std::mt19937_64 rng(seed);
      const WorldLayout l = generate_level(level, rng, p);
      const std::optional<Wall> w = wall_of(l);
      if (!w) {
        ADD_FAILURE() << "no wall";
        continue;
      }
      visit(level, seed, l, *w);
    }
  }
}

// Every wall of the 250 worlds drawn with `p`: one opening, `to_side` from the side walls or
// more; returns the least distance seen from an opening to a side wall.
double check_walls(const CurriculumParams& p) {
  const double to_side = p.wall_opening_to_side_m;
  double nearest_side = 1e9;
  int doors = 0, gaps = 0;
  for_each_wall_world(p, [&](int level, std::uint64_t seed, const WorldLayout& l,
                             const Wall& wall) {
    const Wall* w = &wall;
    const double hy = 0.5 * l.size_y_m, band = 0.5 * l.size_x_m - p.end_zone_m;
    EXPECT_LE(std::abs(w->x), band - 1.0);
    // What the pieces leave open along y in [-hy, hy] (a piece spans y +-1 m).
    std::vector<std::pair<double, double>> open;
    double covered_to = -hy;
    const ObstacleSpec* arch = nullptr;
    for (const ObstacleSpec* o : w->pieces) {
      if (o->type == AssetType::kUArch) {
        EXPECT_EQ(arch, nullptr) << "one door";
        arch = o;
      }
      if (o->p_WO.y() - 1.0 > covered_to + 1e-9) open.push_back({covered_to, o->p_WO.y() - 1});
      covered_to = std::max(covered_to, o->p_WO.y() + 1.0);
      // Inside, or (a run shorter than one fence, next to an opening near the side wall)
      // sticking out through the side wall, never into the opening.
      EXPECT_LT(std::abs(o->p_WO.y()), hy + 1.0 - 1e-9);
      if (to_side >= 1.0) EXPECT_LE(std::abs(o->p_WO.y()), hy + 1e-9);
    }
    if (covered_to < hy - 1e-9) open.push_back({covered_to, hy});
    if (arch) {
      ++doors;
      EXPECT_TRUE(open.empty()) << "the door is the only way through";
      EXPECT_GE(arch->p_WO.y() - 1.0, -hy + to_side - 1e-9);
      EXPECT_LE(arch->p_WO.y() + 1.0, hy - to_side + 1e-9);
      nearest_side = std::min(nearest_side, hy - std::abs(arch->p_WO.y()) - 1.0);
    } else {
      ++gaps;
      if (open.size() != 1u) {
        ADD_FAILURE() << open.size() << " openings";
        return;
      }
      const double width = open[0].second - open[0].first;
      EXPECT_GE(width, 1.4 - 1e-9);
      EXPECT_LE(width, 2.6 + 1e-9);
      EXPECT_GE(open[0].first, -hy + to_side - 1e-9);
      EXPECT_LE(open[0].second, hy - to_side + 1e-9);
      nearest_side = std::min({nearest_side, open[0].first + hy, hy - open[0].second});
    }
    // The level's obstacles less four, 1 m off the wall's line.
    const int others = static_cast<int>(l.obstacles.size() - w->pieces.size());
    std::mt19937_64 plain_rng(seed);
    const int level_obstacles = static_cast<int>(generate_level(level, plain_rng).obstacles.size());
    EXPECT_EQ(others, std::max(0, level_obstacles - 4));
    for (const ObstacleSpec& o : l.obstacles) {
      const bool piece = std::find(w->pieces.begin(), w->pieces.end(), &o) != w->pieces.end();
      if (!piece) EXPECT_GE(std::abs(o.p_WO.x() - w->x), 1.0 - 1e-9);
    }
  });
  EXPECT_GT(doors, 50);  // even odds over 250 worlds
  EXPECT_GT(gaps, 50);
  return nearest_side;
}

TEST(GenerateLevel, WallsCrossTheWholeWidthWithOneOpeningAndStandInForFourObstacles) {
  CurriculumParams p;
  p.wall_fraction = 1;
  EXPECT_GE(check_walls(p), 1.0 - 1e-9);  // the default keeps openings 1 m from the sides
}

// sim.wall_opening_to_side_m = 0: a door or gap may lie against a side wall (wall-door's and
// wall-gap's do), and the worlds are still one-opening walls.
TEST(GenerateLevel, WallOpeningsMayTouchTheSideWallsWhenAllowed) {
  CurriculumParams p;
  p.wall_fraction = 1;
  p.wall_opening_to_side_m = 0;
  EXPECT_LT(check_walls(p), 0.75);  // 50 draws (the levels share the seeds): 0.54 m
  p.wall_opening_to_side_m = 3.8;   // 2 x 3.8 + 2.6 > 10: no room for the widest gap
  std::mt19937_64 rng(1);
  try {
    generate_level(3, rng, p);
    ADD_FAILURE() << "wall_opening_to_side_m 3.8 in a 10 m wide level was accepted";
  } catch (const std::invalid_argument& e) {
    // The message names the bound for this level and the value it got.
    EXPECT_NE(std::string(e.what()).find("must be in [0, 3.7]"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("got 3.8"), std::string::npos) << e.what();
  }
  p.wall_opening_to_side_m = -0.1;
  EXPECT_THROW(generate_level(3, rng, p), std::invalid_argument);
}

// sim.wall_opening_off_line_m = d: the straight spawn-goal line meets at least d of wall on
// either side of where it crosses, so the opening is off the line (wall-door's is 3 m off);
// where the width leaves no room the opening lies against the side wall farther from the line.
TEST(GenerateLevel, WallOpeningsKeepOffTheStraightLineWhenAsked) {
  CurriculumParams p;
  p.wall_fraction = 1;
  p.wall_opening_to_side_m = 0;
  p.wall_opening_off_line_m = 3;
  check_walls(p);  // still one opening per wall, within the side distance
  int placed = 0, at_far_end = 0, near_line_without = 0;
  for_each_wall_world(
      p, [&](int level, std::uint64_t seed, const WorldLayout& l, const Wall& wall) {
        const Wall* w = &wall;
        const double hy = 0.5 * l.size_y_m;
        const double t = (w->x - l.p_WB_spawn.x()) / (l.p_WG.x() - l.p_WB_spawn.x());
        const double y_line = l.p_WB_spawn.y() + t * (l.p_WG.y() - l.p_WB_spawn.y());
        // The opening [lo, hi]: the arch's whole width, or the gap between the pieces.
        double lo = -hy, hi = hy;
        for (const ObstacleSpec* o : w->pieces) {
          if (o->type == AssetType::kUArch) {
            lo = o->p_WO.y() - 1;
            hi = o->p_WO.y() + 1;
            break;
          }
        }
        if (lo == -hy && hi == hy) {
          // Gap: the largest stretch of y no piece covers.
          std::vector<std::pair<double, double>> spans;
          for (const ObstacleSpec* o : w->pieces)
            spans.push_back({o->p_WO.y() - 1, o->p_WO.y() + 1});
          std::sort(spans.begin(), spans.end());
          double covered = -hy, best = 0;
          for (const auto& [a, b] : spans) {
            if (a - covered > best) best = a - covered, lo = covered, hi = a;
            covered = std::max(covered, b);
          }
          if (hy - covered > best) lo = covered, hi = hy;
        }
        const double off = std::max({lo - y_line, y_line - hi, 0.0});
        if (off >= 3 - 1e-9) {
          ++placed;
        } else {
          // No room on either side: against the side wall farther from the line.
          ++at_far_end;
          if (y_line >= 0) {
            EXPECT_NEAR(lo, -hy, 1e-9) << "y_line " << y_line << " opening " << lo << ".." << hi;
          } else {
            EXPECT_NEAR(hi, hy, 1e-9) << "y_line " << y_line << " opening " << lo << ".." << hi;
          }
        }
        // The same world without the option: how often its opening was within 3 m of the line.
        CurriculumParams q = p;
        q.wall_opening_off_line_m = 0;
        std::mt19937_64 plain(seed);
        const WorldLayout m = generate_level(level, plain, q);
        const std::optional<Wall> mw = wall_of(m);
        ASSERT_TRUE(mw);
        near_line_without +=
            std::any_of(mw->pieces.begin(), mw->pieces.end(), [&](const ObstacleSpec* o) {
              return o->type == AssetType::kUArch && std::abs(o->p_WO.y() - y_line) < 4;
            });
      });
  EXPECT_GT(placed, 100);            // most of the 250 walls have room
  EXPECT_GT(at_far_end, 0);          // and the narrow levels' doors on the line do not
  EXPECT_GT(near_line_without, 20);  // without the option many doors sit near the line
  std::mt19937_64 rng(1);
  p.wall_opening_off_line_m = -1;
  EXPECT_THROW(generate_level(3, rng, p), std::invalid_argument);
}

TEST(GenerateLevel, WallsComeInTheirShareOfWorldsAndNeverBelowLevelThree) {
  CurriculumParams p;
  p.wall_fraction = 0.3;
  std::mt19937_64 rng(7);
  int walls = 0;
  for (int k = 0; k < 400; ++k) walls += wall_of(generate_level(5, rng, p)).has_value();
  EXPECT_NEAR(walls / 400.0, 0.3, 0.07);  // ~3 sigma
  p.wall_fraction = 1;
  for (int level = 0; level < 3; ++level) {
    for (int k = 0; k < 20; ++k) EXPECT_FALSE(wall_of(generate_level(level, rng, p))) << level;
  }
  // Without walls nothing is drawn: the worlds are those of the default parameters.
  p.wall_fraction = 0;
  std::mt19937_64 a(11), b(11);
  for (int k = 0; k < 20; ++k) {
    const WorldLayout x = generate_level(5, a, p), y = generate_level(5, b);
    ASSERT_EQ(x.obstacles.size(), y.obstacles.size());
    for (std::size_t i = 0; i < x.obstacles.size(); ++i)
      EXPECT_EQ(x.obstacles[i].p_WO, y.obstacles[i].p_WO);
  }
}

// ---- ObstacleSpec ------------------------------------------------------------------------

TEST(ObstacleSpec, MeshWYawsThenPlacesTheAsset) {
  ObstacleSpec o;
  o.type = AssetType::kPyramid;
  o.p_WO = {1, 2, 0};
  o.yaw_rad = 0.25 * kPi;
  o.scale = {1, 1, 1.5};
  // The 1.6 m square base turned by 45 deg reaches 0.8 * sqrt(2) from the centre along x and y;
  // the 2 m apex is stretched to 3 m.
  const Eigen::AlignedBox3f b = o.mesh_W().bounds();
  const float r = 0.8f * std::sqrt(2.0f);
  EXPECT_LT((b.min() - Eigen::Vector3f(1 - r, 2 - r, 0)).norm(), 1e-5f);
  EXPECT_LT((b.max() - Eigen::Vector3f(1 + r, 2 + r, 3)).norm(), 1e-5f);
}

TEST(ObstacleSpec, CeilingStretchesAboutTheBaseUpToTheTop) {
  ObstacleSpec o;
  o.type = AssetType::kPyramid;  // 1.6 m base, 2.0 m apex
  o.p_WO = {1, 2, 0};
  const Eigen::AlignedBox3f plain = o.mesh_W().bounds();
  const Eigen::AlignedBox3f stretched = o.mesh_W(3.0).bounds();
  EXPECT_FLOAT_EQ(plain.max().z(), 2.0f);
  EXPECT_FLOAT_EQ(stretched.max().z(), 3.0f);  // apex at the 3 m top
  EXPECT_FLOAT_EQ(stretched.min().z(), 0.0f);  // still on the ground
  EXPECT_LT((stretched.min().head<2>() - plain.min().head<2>()).norm(), 1e-6f);  // same base
  EXPECT_LT((stretched.max().head<2>() - plain.max().head<2>()).norm(), 1e-6f);
  // Taller than the top already (a 3.6 m arch at scale 1.2): left as it is, not squashed.
  o.type = AssetType::kUArch;
  o.scale = Eigen::Vector3d::Constant(1.2);
  EXPECT_FLOAT_EQ(o.mesh_W(3.0).bounds().max().z(), 3.6f);
  // A floating mesh is stretched about its own base height p_WO.z.
  o.type = AssetType::kChair;  // 1.7 m
  o.scale = Eigen::Vector3d::Ones();
  o.p_WO = {0, 0, 0.5};
  const Eigen::AlignedBox3f lifted = o.mesh_W(3.0).bounds();
  EXPECT_FLOAT_EQ(lifted.min().z(), 0.5f);
  EXPECT_FLOAT_EQ(lifted.max().z(), 3.0f);
}

TEST(ObstacleSpec, MeshTypeLoadsTheObjFileScaled) {
  const fs::path dir = test_dir();
  ObstacleSpec o;
  o.type = AssetType::kMesh;
  o.mesh_path = write_file(dir / "tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  o.scale = {2, 3, 1};
  o.p_WO = {5, 0, 0};
  const TriangleMesh m = o.mesh_W();
  ASSERT_EQ(m.vertices.size(), 3u);
  EXPECT_EQ(m.vertices[1], Eigen::Vector3f(7, 0, 0));
  EXPECT_EQ(m.vertices[2], Eigen::Vector3f(5, 3, 0));
}

// ---- deploy/envs -------------------------------------------------------------------------

struct EvalEnv {
  const char* name;
  int obstacles;
  double size_x_m, size_y_m;
  int max_steps;
  bool axis_ends = true;  // spawn and goal on the x axis at 1.5 m, 3 m from the end walls
  std::array<double, 3> p_WB_spawn{}, p_WG{};  // else these [m]
};
const EvalEnv kEvalEnvs[] = {
    {"easy", 7, 20, 10, 160},
    {"medium", 9, 20, 10, 160},
    {"hard", 12, 20, 10, 160},
    {"hard-swapped", 12, 20, 10, 160},
    {"large", 25, 30, 15, 250},
    {"wall-door", 5, 20, 10, 160},
    {"slalom", 6, 20, 10, 160},
    {"forest", 14, 20, 10, 160},
    {"pillars", 9, 20, 10, 160},
    {"diagonal", 5, 20, 10, 160, false, {-7, -3.5, 1.0}, {7, 3.5, 2.2}},
    {"arch-gate", 6, 20, 10, 160},
    {"clusters", 7, 20, 10, 160},
    {"funnel", 7, 20, 10, 160},
    {"staggered", 10, 20, 10, 160},
    {"wall-gap", 5, 20, 10, 160, false, {-7, 0.5, 1.3}, {7, -0.5, 1.7}},
    {"wall-door-wide", 8, 24, 12, 200, false, {-9, 0.5, 1.2}, {9, -0.5, 1.8}},
    {"door-right-2m", 5, 20, 10, 160},
    {"slanted-wall", 5, 20, 10, 160, false, {-7, -1, 1.5}, {7, 1, 1.5}},
    {"two-walls-same-side", 10, 20, 10, 160, false, {-7, 0.5, 1.5}, {7, 0.5, 1.5}}};

TEST(EvaluationLayouts, EveryFileLoadsWithItsDocumentedCountSizeAndEnds) {
  for (const EvalEnv& env : kEvalEnvs) {
    SCOPED_TRACE(env.name);
    const WorldLayout l = load_named_layout(env.name, kEnvsDir);
    EXPECT_EQ(l.name, env.name);
    EXPECT_EQ(l.level, -1);
    EXPECT_EQ(static_cast<int>(l.obstacles.size()), env.obstacles);
    EXPECT_EQ(l.size_x_m, env.size_x_m);
    EXPECT_EQ(l.size_y_m, env.size_y_m);
    EXPECT_EQ(l.height_m, 3.0);
    EXPECT_EQ(l.max_steps, env.max_steps);
    // The policy must go around (DESIGN.md §4): every shipped layout says so.
    EXPECT_EQ(l.obstacle_height, ObstacleHeight::kCeiling);
    // Spawn 3 m from the -x wall facing +x, goal 3 m from the +x wall, both at 1.5 m; the
    // diagonal layout's ends are in opposite corners, low and high, and the two later wall
    // layouts' are off the axis and at other heights.
    EXPECT_EQ(l.spawn_yaw_rad, 0.0);
    if (env.axis_ends) {
      EXPECT_EQ(l.p_WB_spawn, Eigen::Vector3d(-0.5 * env.size_x_m + 3, 0, 1.5));
      EXPECT_EQ(l.p_WG, Eigen::Vector3d(0.5 * env.size_x_m - 3, 0, 1.5));
    } else {
      EXPECT_EQ(l.p_WB_spawn,
                Eigen::Vector3d(env.p_WB_spawn[0], env.p_WB_spawn[1], env.p_WB_spawn[2]));
      EXPECT_EQ(l.p_WG, Eigen::Vector3d(env.p_WG[0], env.p_WG[1], env.p_WG[2]));
    }
  }
}

TEST(EvaluationLayouts, ObstacleCentresStayInTheMiddleBand) {
  for (const EvalEnv& env : kEvalEnvs) {
    SCOPED_TRACE(env.name);
    const WorldLayout l = load_named_layout(env.name, kEnvsDir);
    for (const ObstacleSpec& o : l.obstacles) {
      EXPECT_LE(std::abs(o.p_WO.x()), 0.5 * l.size_x_m - 6.0);  // 6 m free at each end
      EXPECT_LE(std::abs(o.p_WO.y()), 0.5 * l.size_y_m);
      EXPECT_GE(o.p_WO.x(), l.p_WB_spawn.x() + 3.0);
    }
  }
}

TEST(EvaluationLayouts, EveryShippedFileIsListedHere) {
  // Solvability and the straight-line tests (solvability_test.cpp) run over this list.
  std::set<std::string> files, listed;
  for (const auto& e : fs::directory_iterator(kEnvsDir)) {
    if (e.path().extension() == ".yaml") files.insert(e.path().stem().string());
  }
  for (const EvalEnv& env : kEvalEnvs) listed.insert(env.name);
  EXPECT_EQ(files, listed);
}

TEST(EvaluationLayouts, HardSwappedIsHardWithChairAndStoneExchanged) {
  const WorldLayout hard = load_named_layout("hard", kEnvsDir);
  const WorldLayout swapped = load_named_layout("hard-swapped", kEnvsDir);
  ASSERT_EQ(hard.obstacles.size(), swapped.obstacles.size());
  EXPECT_EQ(hard.p_WB_spawn, swapped.p_WB_spawn);
  EXPECT_EQ(hard.p_WG, swapped.p_WG);
  int chair = -1, stone = -1;
  for (int i = 0; i < static_cast<int>(hard.obstacles.size()); ++i) {
    if (hard.obstacles[i].type == AssetType::kChair) chair = i;
    if (hard.obstacles[i].type == AssetType::kStone) stone = i;
  }
  ASSERT_GE(chair, 0);
  ASSERT_GE(stone, 0);
  for (int i = 0; i < static_cast<int>(hard.obstacles.size()); ++i) {
    SCOPED_TRACE(i);
    const ObstacleSpec& h = hard.obstacles[i];
    const ObstacleSpec& s = swapped.obstacles[i];
    EXPECT_EQ(s.p_WO, h.p_WO);  // every slot keeps its position
    // The chair and the stone take each other's type, yaw and scale; all else is unchanged.
    const ObstacleSpec& expected =
        i == chair ? hard.obstacles[stone] : (i == stone ? hard.obstacles[chair] : h);
    EXPECT_EQ(s.type, expected.type);
    EXPECT_EQ(s.yaw_rad, expected.yaw_rad);
    EXPECT_EQ(s.scale, expected.scale);
  }
  // In hard the stone blocks the centre and the chair stands on the left (+y).
  EXPECT_LT(std::abs(hard.obstacles[stone].p_WO.y()), 0.5);
  EXPECT_GT(hard.obstacles[chair].p_WO.y(), 1.0);
}

TEST(EvaluationLayouts, UnknownNameListsTheAvailableLayouts) {
  try {
    load_named_layout("impossible", kEnvsDir);
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_TRUE(contains(what, "impossible")) << what;
    for (const EvalEnv& env : kEvalEnvs) EXPECT_TRUE(contains(what, env.name)) << what;
  }
}

// ---- YAML --------------------------------------------------------------------------------

TEST(LayoutYaml, SaveThenLoadReproducesTheLayoutExactly) {
  const fs::path dir = test_dir();
  std::mt19937_64 rng(3);
  WorldLayout l = generate_level(7, rng);  // irrational doubles everywhere
  l.level = -1;                            // files carry no level
  l.name = "round trip: #1";               // needs quoting in YAML
  ObstacleSpec mesh;
  mesh.type = AssetType::kMesh;
  mesh.mesh_path = write_file(dir / "rock.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  mesh.p_WO = {1.0 / 3.0, -0.1, 0.25};
  mesh.yaw_rad = -2.0 / 3.0;
  mesh.scale = {0.1, 0.2, 0.3};
  l.obstacles.push_back(mesh);
  const std::string path = (dir / "layout.yaml").string();
  save_layout(l, path);
  const WorldLayout back = load_layout(path);
  expect_same_layout(back, l);
  // Saved again, the file is the same text.
  const std::string path2 = (dir / "layout2.yaml").string();
  save_layout(back, path2);
  std::ifstream f1(path), f2(path2);
  const std::string t1((std::istreambuf_iterator<char>(f1)), {});
  const std::string t2((std::istreambuf_iterator<char>(f2)), {});
  EXPECT_EQ(t1, t2);
  EXPECT_TRUE(contains(t1, "file: rock.obj")) << t1;  // relative to the YAML's directory
}

TEST(LayoutYaml, EvaluationLayoutsSurviveSaveAndLoad) {
  const fs::path dir = test_dir();
  for (const EvalEnv& env : kEvalEnvs) {
    SCOPED_TRACE(env.name);
    const WorldLayout l = load_named_layout(env.name, kEnvsDir);
    const std::string path = (dir / (std::string(env.name) + ".yaml")).string();
    save_layout(l, path);
    expect_same_layout(load_layout(path), l);
  }
}

TEST(LayoutYaml, RelativeMeshFileIsResolvedAgainstTheYamlDirectory) {
  const fs::path dir = test_dir();
  fs::create_directories(dir / "meshes");
  write_file(dir / "meshes" / "rock.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  const std::string path =
      write_file(dir / "with_mesh.yaml",
                 "size: [20, 10]\nmax_steps: 160\n"
                 "spawn: {position: [-7, 0, 1.5]}\ngoal: [7, 0, 1.5]\n"
                 "obstacles:\n"
                 "  - {type: mesh, file: meshes/rock.obj, position: [0, 0]}\n");
  const WorldLayout l = load_layout(path);
  ASSERT_EQ(l.obstacles.size(), 1u);
  EXPECT_EQ(fs::path(l.obstacles[0].mesh_path), (dir / "meshes" / "rock.obj").lexically_normal());
  EXPECT_EQ(l.obstacles[0].mesh_W().triangles.size(), 1u);
  // Optional keys take their defaults; the name defaults to the file's stem.
  EXPECT_EQ(l.name, "with_mesh");
  EXPECT_EQ(l.height_m, 3.0);
  EXPECT_EQ(l.spawn_yaw_rad, 0.0);
  EXPECT_EQ(l.obstacles[0].scale, Eigen::Vector3d::Ones());
}

// A valid file with one line replaced, for the error tests.
std::string layout_text(const std::string& obstacle_line = "", const std::string& extra_line = "") {
  return "name: t\nsize: [20, 10]\nheight: 3.0\nmax_steps: 160\n"
         "spawn: {position: [-7, 0, 1.5], yaw: 0}\ngoal: [7, 0, 1.5]\n" +
         extra_line + "obstacles:\n  - {type: stone, position: [-3, 1.0], yaw: 0.3}\n" +
         obstacle_line;
}

TEST(LayoutYaml, ObstacleHeightIsReadWrittenAndDefaultsToCeiling) {
  const fs::path dir = test_dir();
  EXPECT_EQ(load_layout(write_file(dir / "default.yaml", layout_text())).obstacle_height,
            ObstacleHeight::kCeiling);
  const WorldLayout asset =
      load_layout(write_file(dir / "asset.yaml", layout_text("", "obstacle_height: asset\n")));
  EXPECT_EQ(asset.obstacle_height, ObstacleHeight::kAsset);
  save_layout(asset, (dir / "saved.yaml").string());
  EXPECT_EQ(load_layout((dir / "saved.yaml").string()).obstacle_height, ObstacleHeight::kAsset);
  const std::string what =
      load_error(write_file(dir / "bad.yaml", layout_text("", "obstacle_height: roof\n")));
  EXPECT_TRUE(contains(what, "'obstacle_height'")) << what;
  EXPECT_TRUE(contains(what, "asset, ceiling")) << what;
}

TEST(LayoutYaml, UnknownKeysAreRejectedByName) {
  const fs::path dir = test_dir();
  struct Case {
    std::string text, key;
  };
  const Case cases[] = {
      {layout_text("", "colour: red\n"), "'colour'"},
      {layout_text("  - {type: chair, position: [0, 0], color: 1}\n"), "'obstacles[1].color'"},
      {"size: [20, 10]\nmax_steps: 160\nspawn: {position: [-7, 0, 1.5], pitch: 0}\n"
       "goal: [7, 0, 1.5]\n",
       "'spawn.pitch'"},
  };
  for (const Case& c : cases) {
    const std::string path = write_file(dir / "unknown.yaml", c.text);
    const std::string what = load_error(path);
    EXPECT_TRUE(contains(what, path)) << what;
    EXPECT_TRUE(contains(what, c.key)) << what;
    EXPECT_TRUE(contains(what, "unknown key")) << what;
  }
}

TEST(LayoutYaml, WrongTypesAreRejectedByKey) {
  const fs::path dir = test_dir();
  struct Case {
    std::string text, key;
  };
  const Case cases[] = {
      {layout_text("  - {type: chair, position: [0, zero]}\n"), "'obstacles[1].position[1]'"},
      {layout_text("  - {type: chair, position: [0, 0, 0, 0]}\n"), "'obstacles[1].position'"},
      {layout_text("  - {type: sofa, position: [0, 0]}\n"), "'obstacles[1].type'"},
      {layout_text("  - {type: chair, position: [0, 0], scale: [1, 1]}\n"), "'obstacles[1].scale'"},
      {layout_text("  - {type: mesh, position: [0, 0]}\n"), "'obstacles[1].file'"},
      {layout_text("  - {type: chair, file: x.obj, position: [0, 0]}\n"),
       "'obstacles[1].file' (line 9): only allowed for type 'mesh'"},
      {"size: [20, 10]\nmax_steps: 16.5\nspawn: {position: [-7, 0, 1.5]}\ngoal: [7, 0, 1.5]\n",
       "'max_steps'"},
      {"size: 20\nmax_steps: 160\nspawn: {position: [-7, 0, 1.5]}\ngoal: [7, 0, 1.5]\n", "'size'"},
      {"size: [20, 10]\nmax_steps: 160\nspawn: [-7, 0, 1.5]\ngoal: [7, 0, 1.5]\n", "'spawn'"},
  };
  for (const Case& c : cases) {
    const std::string path = write_file(dir / "types.yaml", c.text);
    const std::string what = load_error(path);
    EXPECT_TRUE(contains(what, path)) << what;
    EXPECT_TRUE(contains(what, c.key)) << what;
  }
  // The bad type also lists the allowed asset names.
  const std::string path =
      write_file(dir / "sofa.yaml", layout_text("  - {type: sofa, position: [0, 0]}\n"));
  EXPECT_TRUE(contains(load_error(path), "pine_tree"));
}

TEST(LayoutYaml, MissingRequiredKeysAreRejectedByName) {
  const fs::path dir = test_dir();
  const std::string full =
      "size: [20, 10]\nmax_steps: 160\nspawn: {position: [-7, 0, 1.5]}\ngoal: [7, 0, 1.5]\n";
  for (const std::string key : {"size", "max_steps", "spawn", "goal"}) {
    std::string text;
    std::istringstream lines(full);
    for (std::string line; std::getline(lines, line);) {
      if (line.rfind(key + ":", 0) != 0) text += line + "\n";
    }
    const std::string what = load_error(write_file(dir / "missing.yaml", text));
    EXPECT_TRUE(contains(what, "'" + key + "'")) << what;
    EXPECT_TRUE(contains(what, "missing")) << what;
  }
  const std::string what = load_error(
      write_file(dir / "missing_pos.yaml", full + "obstacles:\n  - {type: chair, yaw: 1}\n"));
  EXPECT_TRUE(contains(what, "'obstacles[0].position'")) << what;
}

TEST(LayoutYaml, PositionsOutsideTheEnclosureAreRejected) {
  const fs::path dir = test_dir();
  const std::string spawn_out = load_error(write_file(
      dir / "out.yaml",
      "size: [20, 10]\nmax_steps: 160\nspawn: {position: [-11, 0, 1.5]}\ngoal: [7, 0, 1.5]\n"));
  EXPECT_TRUE(contains(spawn_out, "'spawn.position'")) << spawn_out;
  const std::string obstacle_out = load_error(
      write_file(dir / "out2.yaml", layout_text("  - {type: chair, position: [0, 6]}\n")));
  EXPECT_TRUE(contains(obstacle_out, "'obstacles[1].position'")) << obstacle_out;
}

TEST(LayoutYaml, MissingOrInvalidFilesNameTheFile) {
  const fs::path dir = test_dir();
  const std::string missing = (dir / "nope.yaml").string();
  EXPECT_TRUE(contains(load_error(missing), missing));
  const std::string broken = write_file(dir / "broken.yaml", "size: [20, 10\n");
  EXPECT_TRUE(contains(load_error(broken), broken));
  const std::string list = write_file(dir / "list.yaml", "- 1\n- 2\n");
  EXPECT_TRUE(contains(load_error(list), "mapping"));
}

// What a collision hit: the nearest of the obstacles (at the layout's obstacle height), the
// walls and the ground.
TEST(NearestSurface, NamesTheObstacleWallOrGroundAndHonoursTheObstacleHeight) {
  WorldLayout w;  // 16 x 8 x 3 m
  ObstacleSpec fence;
  fence.type = AssetType::kFence;  // x in [-0.04, 0.04], y in [-1, 1], 1.6 m tall as an asset
  w.obstacles = {fence};
  const NearestSurface f = nearest_surface(w, {0.5, 0.0, 1.5});
  EXPECT_EQ(f.obstacle, 0);
  EXPECT_EQ(f.what, "fence");
  EXPECT_NEAR(f.distance_m, 0.46, 1e-3);
  EXPECT_NEAR(f.p_W.x(), 0.04, 1e-3);
  const NearestSurface wall = nearest_surface(w, {0.5, 3.8, 1.5});
  EXPECT_EQ(wall.what, "wall");
  EXPECT_EQ(wall.obstacle, -1);
  EXPECT_NEAR(wall.distance_m, 0.2, 1e-9);
  EXPECT_TRUE(wall.p_W.isApprox(Eigen::Vector3d(0.5, 4.0, 1.5)));
  EXPECT_NEAR(nearest_surface(w, {-7.9, 0.0, 1.5}).p_W.x(), -8.0, 1e-9);
  const NearestSurface ground = nearest_surface(w, {5.0, 0.0, 0.1});
  EXPECT_EQ(ground.what, "ground");
  EXPECT_NEAR(ground.distance_m, 0.1, 1e-9);
  // 0.3 m beside the fence at 2.5 m: its ceiling-height version is 0.26 m away, the 1.6 m
  // asset's top edge sqrt(0.26^2 + 0.9^2) m.
  w.obstacle_height = ObstacleHeight::kCeiling;
  EXPECT_NEAR(nearest_surface(w, {0.3, 0.0, 2.5}).distance_m, 0.26, 1e-3);
  w.obstacle_height = ObstacleHeight::kAsset;
  EXPECT_NEAR(nearest_surface(w, {0.3, 0.0, 2.5}).distance_m, std::hypot(0.26, 0.9), 1e-3);
}

TEST(ObstacleCaps, SitAboveTheBoundOverEachFootprintAndOnlyForCeilingHeightWorlds) {
  WorldLayout w;  // 16 x 8 x 3 m
  w.obstacle_height = ObstacleHeight::kCeiling;
  ObstacleSpec fence, pyramid;
  fence.type = AssetType::kFence;  // x in [-0.04, 0.04], y in [-1, 1] in its frame
  fence.p_WO = Eigen::Vector3d(1.0, 2.0, 0.0);
  fence.yaw_rad = M_PI / 2;            // rotated: x_W in [0, 2], y_W in [1.96, 2.04]
  pyramid.type = AssetType::kPyramid;  // a 1.6 m square base, apex at the bound
  pyramid.p_WO = Eigen::Vector3d(-3.0, 0.0, 0.0);
  w.obstacles = {fence, pyramid};
  EXPECT_TRUE(build_obstacle_caps(w, 0.0).vertices.empty());
  const TriangleMesh caps = build_obstacle_caps(w, 1.5);
  ASSERT_EQ(caps.vertices.size(), 2 * make_box({0, 0, 0}, {1, 1, 1}).vertices.size());
  for (const Eigen::Vector3f& v : caps.vertices) {
    EXPECT_TRUE(std::abs(v.z() - 3.0f) < 1e-5f || std::abs(v.z() - 4.5f) < 1e-5f) << v.z();
  }
  const std::size_t half = caps.vertices.size() / 2;
  Eigen::AlignedBox3f fence_cap, pyramid_cap;
  for (std::size_t i = 0; i < caps.vertices.size(); ++i) {
    (i < half ? fence_cap : pyramid_cap).extend(caps.vertices[i]);
  }
  EXPECT_TRUE(fence_cap.min().isApprox(Eigen::Vector3f(0.0f, 1.96f, 3.0f), 1e-4f));
  EXPECT_TRUE(fence_cap.max().isApprox(Eigen::Vector3f(2.0f, 2.04f, 4.5f), 1e-4f));
  EXPECT_TRUE(pyramid_cap.min().isApprox(Eigen::Vector3f(-3.8f, -0.8f, 3.0f), 1e-4f));
  EXPECT_TRUE(pyramid_cap.max().isApprox(Eigen::Vector3f(-2.2f, 0.8f, 4.5f), 1e-4f));
  // The scene below the bound is unchanged: the capped mesh is the uncapped one plus caps.
  const TriangleMesh open = build_scene_mesh(w, 0.0), capped = build_scene_mesh(w, 1.5);
  ASSERT_EQ(capped.vertices.size(), open.vertices.size() + caps.vertices.size());
  EXPECT_TRUE(std::equal(open.vertices.begin(), open.vertices.end(), capped.vertices.begin()));
  // Obstacles at their asset height can be flown over: no caps.
  w.obstacle_height = ObstacleHeight::kAsset;
  EXPECT_TRUE(build_obstacle_caps(w, 1.5).vertices.empty());
}

}  // namespace
}  // namespace navrl::sim
