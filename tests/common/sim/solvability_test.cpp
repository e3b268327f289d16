// The occupancy grid and the solvability search against closed-form geometry, the door
// layout, every shipped layout and generated worlds of every level.
#include "sim/solvability.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <utility>

#include "sim/occupancy.h"
#include "sim/scene.h"

#ifndef NAVRL_SOURCE_DIR
#define NAVRL_SOURCE_DIR "/work/main"
#endif

namespace navrl::sim {
namespace {

namespace fs = std::filesystem;

const std::string kEnvsDir = std::string(NAVRL_SOURCE_DIR) + "/deploy/envs";
const CollisionBody kBody;  // 0.50 x 0.50 x 0.15 m: circumradius 0.3536 m, inradius 0.25 m

// A 10 x 6 x 3 m enclosure, spawn (-3, 0, 1.5) facing +x, goal (3, 0, 1.5), no obstacles.
WorldLayout open_box() {
  WorldLayout l;
  l.name = "box";
  l.size_x_m = 10;
  l.size_y_m = 6;
  l.height_m = 3;
  l.p_WB_spawn = {-3, 0, 1.5};
  l.p_WG = {3, 0, 1.5};
  return l;
}

// An axis-aligned box obstacle [lo, hi] in W, through an OBJ file (the mesh obstacle type),
// so that the tests have exact, closed-form geometry.
ObstacleSpec box(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
  // ctest runs each test in a process of its own, two at a time: the pid keeps their files
  // apart (one truncating a file the other was reading made a test fail now and then).
  static int counter = 0;
  const fs::path path =
      fs::temp_directory_path() / ("navrl_solvability_box_" + std::to_string(getpid()) + "_" +
                                   std::to_string(counter++) + ".obj");
  const TriangleMesh m = make_box(lo, hi);
  std::ofstream out(path);
  for (const Eigen::Vector3f& v : m.vertices) {
    out << "v " << v.x() << ' ' << v.y() << ' ' << v.z() << '\n';
  }
  for (const Eigen::Vector3i& t : m.triangles) {
    out << "f " << t[0] + 1 << ' ' << t[1] + 1 << ' ' << t[2] + 1 << '\n';
  }
  ObstacleSpec o;
  o.type = AssetType::kMesh;
  o.mesh_path = path.string();
  return o;
}

// A ceiling-height wall 0.1 m thick at x = 0 over y in [y0, y1].
ObstacleSpec wall(float y0, float y1) { return box({-0.05f, y0, 0.0f}, {0.05f, y1, 3.0f}); }

ObstacleSpec fence(double x, double y, double yaw = 0) {
  ObstacleSpec o;
  o.type = AssetType::kFence;
  o.p_WO = {x, y, 0};
  o.yaw_rad = yaw;
  return o;
}

// ---- occupancy --------------------------------------------------------------------------

TEST(Occupancy, BoxBlocksExactlyItsCylinderInflation) {
  // A 0.2 m cube on the ground at the origin. A cell centre is blocked iff some cube point
  // lies within r = 0.3536 + 0.1 / sqrt(2) = 0.4243 m horizontally and h = 0.075 + 0.05 =
  // 0.125 m vertically. Cells at height 0.45 (0.25 above the cube's top at 0.2: free
  // vertically) and cells at 0.25 (0.05 above it: blocked if horizontally near).
  WorldLayout l = open_box();
  TriangleMesh cube = make_box({-0.1f, -0.1f, 0.0f}, {0.1f, 0.1f, 0.2f});
  const OccupancyGrid g(l, cube, kBody, 0.1);
  const double r = kBody.horizontal_circumradius_m() + 0.1 / std::sqrt(2.0);
  int checked = 0;
  for (int i = 0; i < static_cast<int>(g.size()); ++i) {
    const Eigen::Vector3d c = g.centre(i);
    if (std::abs(c.x()) > 1.0 || std::abs(c.y()) > 1.0 || c.z() > 0.5) continue;
    // Horizontal distance from the centre to the 0.2 m square.
    const Eigen::Vector2d d = (c.head<2>().cwiseAbs().array() - 0.1).cwiseMax(0.0);
    const bool near_h = d.norm() <= r;
    const bool near_z = c.z() - 0.2 <= 0.125;  // above the cube; the ground blocks below 0.125
    const bool ground = c.z() < 0.125;
    if (std::abs(d.norm() - r) < 1e-9) continue;  // on the boundary: either is fine
    EXPECT_EQ(g.blocked(i), ground || (near_h && near_z)) << c.transpose();
    ++checked;
  }
  EXPECT_GT(checked, 1000);
}

TEST(Occupancy, WallsGroundAndTopBoundAreBlocked) {
  const WorldLayout l = open_box();
  const OccupancyGrid g(l, TriangleMesh{}, kBody, 0.1);
  const double r = kBody.horizontal_circumradius_m() + 0.1 / std::sqrt(2.0);
  for (int i = 0; i < static_cast<int>(g.size()); ++i) {
    const Eigen::Vector3d c = g.centre(i);
    const bool inside =
        5 - std::abs(c.x()) >= r && 3 - std::abs(c.y()) >= r && c.z() >= 0.125 && c.z() <= 3.0;
    EXPECT_EQ(g.blocked(i), !inside) << c.transpose();
  }
}

TEST(Occupancy, SegmentFreeFollowsEveryCellOnTheWay) {
  WorldLayout l = open_box();
  l.obstacles = {wall(-0.5f, 0.5f)};
  const TriangleMesh m = build_obstacle_mesh(l);
  const OccupancyGrid g(l, m, kBody, 0.1);
  EXPECT_FALSE(g.segment_free({-2, 0, 1.5}, {2, 0, 1.5}));  // through the slab
  EXPECT_TRUE(g.segment_free({-2, 2, 1.5}, {2, 2, 1.5}));   // 1.5 m beside it
  EXPECT_TRUE(g.segment_free({-2, 2, 1.2}, {-1, 2.1, 2.2}));
  EXPECT_FALSE(g.segment_free({-2, 2, 1.5}, {-2, 2, 3.5}));  // leaves the grid
}

TEST(ExactQueries, CylinderTouchesAndInsideSolid) {
  const TriangleMesh cube = make_box({-0.5f, -0.5f, 0.0f}, {0.5f, 0.5f, 1.0f});
  EXPECT_TRUE(cylinder_touches(cube, {0.8, 0, 0.5}, 0.31, 0.1));  // 0.3 m from the face
  EXPECT_FALSE(cylinder_touches(cube, {0.8, 0, 0.5}, 0.29, 0.1));
  EXPECT_TRUE(cylinder_touches(cube, {0, 0, 1.09}, 0.1, 0.1));  // 0.09 above the top
  EXPECT_FALSE(cylinder_touches(cube, {0, 0, 1.11}, 0.1, 0.1));
  EXPECT_TRUE(inside_solid(cube, {0.1, 0.2, 0.5}));
  EXPECT_FALSE(inside_solid(cube, {0.1, 0.2, 1.5}));
  EXPECT_FALSE(inside_solid(cube, {0.7, 0.2, 0.5}));
  // Overlapping closed parts (assets are such unions): inside either is inside.
  TriangleMesh two = cube;
  two.append(make_box({0.0f, -0.2f, 0.2f}, {1.0f, 0.2f, 0.6f}));
  EXPECT_TRUE(inside_solid(two, {0.2, 0.0, 0.4}));  // inside both
  EXPECT_TRUE(inside_solid(two, {0.8, 0.0, 0.4}));  // only in the second
  EXPECT_FALSE(inside_solid(two, {0.8, 0.0, 0.8}));
}

// ---- the search -------------------------------------------------------------------------

TEST(Solvability, OpenBoxPathIsTheStraightLine) {
  const SolvabilityReport r = check_solvable(open_box(), kBody);
  ASSERT_TRUE(r.solvable) << r.reason;
  // 6 m straight; the line-of-sight path joins spawn and goal through cell centres at most
  // half a cell diagonal (0.087 m) off the line at each end.
  EXPECT_GE(r.shortest_path_m, 6.0 - 1e-9);
  EXPECT_LT(r.shortest_path_m, 6.0 + 0.05);
  EXPECT_FALSE(r.straight_line_blocked);
}

TEST(Solvability, DetourAroundAWallEndMatchesTheClosedForm) {
  // A ceiling-height wall at x = 0 from the y = -3 side wall to y = 1. The path must cross
  // x = 0 at y >= 1 + r (r = 0.354 m, the circumradius; the grid keeps 0.424 m), so it is at
  // least 2 sqrt(3^2 + (1 + r)^2) = 6.58 m long; going round the grid's inflated end and the
  // wall's 0.1 m thickness costs at most ~0.1 m more, cell corners a little.
  WorldLayout l = open_box();
  l.obstacles = {wall(-3.0f, 1.0f)};
  const SolvabilityReport r = check_solvable(l, kBody);
  ASSERT_TRUE(r.solvable) << r.reason;
  const double rc = kBody.horizontal_circumradius_m();
  const double lower = 2 * std::hypot(3.0, 1.0 + rc);
  EXPECT_GE(r.shortest_path_m, lower);
  EXPECT_LT(r.shortest_path_m, lower + 0.25);
  EXPECT_TRUE(r.straight_line_blocked);
  for (std::size_t k = 1; k < r.path_W.size(); ++k) {
    const Eigen::Vector3d a = r.path_W[k - 1], b = r.path_W[k];
    if ((a.x() < 0) == (b.x() < 0)) continue;
    EXPECT_GE((a + (b - a) * (-a.x() / (b.x() - a.x()))).y(), 1 + rc);
  }
}

TEST(Solvability, GapNarrowerThanTheSearchMarginIsNotAWay) {
  // Two ceiling-height walls leave a gap at y in [1, 1 + gap]; the rest of the width is shut.
  // The 0.5 m body would fit a 0.7 m gap head-on, but the search is conservative (any yaw,
  // plus the grid margin): it needs 2 x (0.354 + 0.071) = 0.85 m at 0.1 m cells.
  for (const auto& [gap_m, solvable] :
       std::vector<std::pair<float, bool>>{{0.45f, false}, {0.7f, false}, {1.0f, true}}) {
    SCOPED_TRACE(gap_m);
    WorldLayout l = open_box();
    l.obstacles = {wall(-3.0f, 1.0f), wall(1.0f + gap_m, 3.0f)};
    EXPECT_EQ(check_solvable(l, kBody).solvable, solvable);
  }
}

TEST(Solvability, ObstacleHeightDecidesWhetherAFenceWallCanBeOverflown) {
  // Three fences shut the 6 m width at x = 0. At their asset height (1.6 m) the body passes
  // above them (centre above 1.6 + 0.075 m, below the 3 m bound); stretched to the ceiling
  // it cannot, and there is no other way.
  WorldLayout l = open_box();
  l.obstacles = {fence(0, -2), fence(0, 0), fence(0, 2)};
  l.obstacle_height = ObstacleHeight::kAsset;
  const SolvabilityReport over = check_solvable(l, kBody);
  ASSERT_TRUE(over.solvable) << over.reason;
  double top = 0;
  for (const Eigen::Vector3d& p : over.path_W) top = std::max(top, p.z());
  EXPECT_GT(top, 1.6 + 0.075);
  l.obstacle_height = ObstacleHeight::kCeiling;
  const SolvabilityReport shut = check_solvable(l, kBody);
  EXPECT_FALSE(shut.solvable);
  EXPECT_EQ(shut.reason, "no collision-free path from spawn to goal");
}

TEST(Solvability, TheFenceCannotBeFlownThroughButASmallEnoughBodyCouldSlipThrough) {
  // The posts stand 0.40 m apart (0.48 m pitch, 0.08 m posts): a 0.5 m body does not fit,
  // while a 0.12 m one does, even with the search's margins (0.12 m around it at 0.05 m
  // cells), between two rails. Ceiling height: no way over.
  WorldLayout l = open_box();
  l.obstacles = {fence(0, -2), fence(0, 0), fence(0, 2)};
  l.obstacle_height = ObstacleHeight::kCeiling;
  EXPECT_FALSE(check_solvable(l, kBody).solvable);
  const CollisionBody tiny{0.12, 0.12, 0.12};
  SolvabilityParams fine;
  fine.resolution_m = 0.05;
  const SolvabilityReport slip = check_solvable(l, tiny, fine);
  EXPECT_TRUE(slip.solvable) << slip.reason;
}

TEST(Solvability, CeilingWallWithOneUArchDoorIsSolvableOnlyThroughTheDoor) {
  const WorldLayout door = load_layout(kEnvsDir + "/wall-door.yaml");
  ASSERT_EQ(door.obstacle_height, ObstacleHeight::kCeiling);
  const SolvabilityReport r = check_solvable(door, kBody);
  ASSERT_TRUE(r.solvable) << r.reason;
  EXPECT_TRUE(r.straight_line_blocked);
  // The path crosses the wall plane x = 0 inside the arch's opening: y in [3.3, 4.7] and
  // below its 2.7 m lintel, body margins included.
  bool crossed = false;
  for (std::size_t k = 1; k < r.path_W.size(); ++k) {
    const Eigen::Vector3d a = r.path_W[k - 1], b = r.path_W[k];
    if ((a.x() < 0) == (b.x() < 0)) continue;
    const Eigen::Vector3d p = a + (b - a) * (-a.x() / (b.x() - a.x()));
    EXPECT_GT(p.y(), 3.3 + kBody.horizontal_circumradius_m());
    EXPECT_LT(p.y(), 4.7 - kBody.horizontal_circumradius_m());
    EXPECT_LT(p.z(), 2.7 - 0.5 * kBody.height_m);
    crossed = true;
  }
  EXPECT_TRUE(crossed);
  // The shortest way crosses x = 0 at the opening's lower edge plus the body's radius,
  // y = 3.3 + 0.354: 2 sqrt(7^2 + 3.654^2) = 15.79 m; the grid keeps 0.07 m more and goes
  // round the 0.3 m deep pillar.
  const double lower = 2 * std::hypot(7.0, 3.3 + kBody.horizontal_circumradius_m());
  EXPECT_GE(r.shortest_path_m, lower);
  EXPECT_LT(r.shortest_path_m, lower + 0.3);
  // Shut the door (a fence in the arch's place): no way at all.
  WorldLayout shut = door;
  for (ObstacleSpec& o : shut.obstacles) {
    if (o.type == AssetType::kUArch) o = fence(o.p_WO.x(), o.p_WO.y());
  }
  EXPECT_FALSE(check_solvable(shut, kBody).solvable);
}

TEST(Solvability, SpawnInsideAnObstacleOrTooCloseToItIsReported) {
  WorldLayout l = open_box();
  l.obstacles = {box({-4.0f, -1.0f, 0.0f}, {-2.0f, 1.0f, 3.0f})};  // around the spawn
  EXPECT_EQ(check_solvable(l, kBody).reason, "spawn is inside an obstacle");
  l.obstacles = {box({-2.8f, -0.5f, 0.0f}, {-2.7f, 0.5f, 3.0f})};  // 0.2 m ahead of it
  const SolvabilityReport r = check_solvable(l, kBody);
  EXPECT_FALSE(r.solvable);
  EXPECT_NE(r.reason.find("does not fit at the spawn"), std::string::npos) << r.reason;
}

// ---- shipped layouts and generated worlds ------------------------------------------------

std::vector<WorldLayout> shipped_layouts() {
  std::vector<WorldLayout> out;
  for (const auto& e : fs::directory_iterator(kEnvsDir)) {
    if (e.path().extension() == ".yaml") out.push_back(load_layout(e.path().string()));
  }
  return out;
}

TEST(ShippedLayouts, EveryOneIsSolvableForTheCollisionBodyAtBothObstacleHeights) {
  const std::vector<WorldLayout> layouts = shipped_layouts();
  ASSERT_GE(layouts.size(), 6u);
  for (WorldLayout l : layouts) {
    for (ObstacleHeight h : {ObstacleHeight::kCeiling, ObstacleHeight::kAsset}) {
      SCOPED_TRACE(l.name + " " + obstacle_height_name(h));
      l.obstacle_height = h;
      const SolvabilityReport r = check_solvable(l, kBody);
      EXPECT_TRUE(r.solvable) << r.reason;
      // Never shorter than the straight line between spawn and goal.
      EXPECT_GE(r.shortest_path_m, (l.p_WG - l.p_WB_spawn).norm() - 1e-9);
    }
  }
}

TEST(ShippedLayouts, TheStraightLineIsBlockedIn3DInEvery20x10Layout) {
  // Thesis §7.2.1: obstacles stand in the line of sight, so every straight flight to the goal
  // needs avoidance, at the flight height, not only in a 2-D footprint.
  int checked = 0;
  for (const WorldLayout& l : shipped_layouts()) {
    if (l.size_x_m != 20 || l.size_y_m != 10) continue;
    SCOPED_TRACE(l.name);
    EXPECT_TRUE(straight_line_blocked(l, build_obstacle_mesh(l), kBody));
    ++checked;
  }
  // easy, medium, hard, hard-swapped, wall-door, slalom, forest, pillars, diagonal,
  // arch-gate, clusters, funnel, staggered, wall-gap, door-right-2m, slanted-wall,
  // two-walls-same-side
  EXPECT_EQ(checked, 17);
}

// Hands out `seeds` worlds of each level from `first_level` at both obstacle heights, with
// walls in `wall_fraction` of them, through the generator's reset check (2-D columns, else
// 3-D, at 0.2 m), and expects the fine search (0.1 m) to agree: both are conservative.
// Returns the regenerations and the worlds handed out.
std::pair<int, int> expect_solvable_worlds(int first_level, std::uint64_t seeds,
                                           double wall_fraction) {
  SolvabilityParams reset_check;
  reset_check.resolution_m = 0.2;
  int regenerations = 0, worlds = 0;
  for (int level = first_level; level < kNumLevels; ++level) {
    for (ObstacleHeight h : {ObstacleHeight::kCeiling, ObstacleHeight::kAsset}) {
      CurriculumParams p;
      p.wall_fraction = wall_fraction;
      p.obstacle_height.fill(h);
      for (std::uint64_t seed = 0; seed < seeds; ++seed) {
        SCOPED_TRACE("level " + std::to_string(level) + " " + obstacle_height_name(h) + " seed " +
                     std::to_string(seed) + " walls " + std::to_string(wall_fraction));
        std::mt19937_64 rng(seed);
        const GeneratedWorld w = generate_solvable_level(level, rng, p, kBody, reset_check);
        const SolvabilityReport r = check_solvable(w.layout, kBody);
        EXPECT_TRUE(r.solvable) << r.reason;
        regenerations += w.regenerations;
        ++worlds;
      }
    }
  }
  return {regenerations, worlds};
}

TEST(GeneratedWorlds, EveryLevelHandsOutOnlySolvableWorlds) { expect_solvable_worlds(0, 4, 0); }

TEST(GeneratedWorlds, WallWorldsAreHandedOutSolvableAtBothObstacleHeights) {
  // A wall leaves one opening; most draws must still be solvable as they are.
  const auto [regenerations, worlds] = expect_solvable_worlds(3, 3, 1);
  EXPECT_LT(regenerations, 3 * worlds) << "walls make most draws unsolvable";
}

TEST(GeneratedWorlds, UnsolvableDrawsAreRegeneratedAndCounted) {
  // Nine obstacles scaled 4-5x (fences 8-10 m wide) in the 10 m wide level-5 world at ceiling
  // height often wall it off (6 of 16 draws for these seeds); the generator must redraw
  // those, deterministically, and hand out only worlds the fine search proves solvable.
  CurriculumParams p;
  p.scale_min = 4.0;
  p.scale_max = 5.0;
  SolvabilityParams check;
  check.resolution_m = 0.2;
  int regenerated = 0;
  for (std::uint64_t seed = 0; seed < 10; ++seed) {
    std::mt19937_64 a(seed), b(seed);
    const GeneratedWorld w = generate_solvable_level(5, a, p, kBody, check);
    const GeneratedWorld again = generate_solvable_level(5, b, p, kBody, check);
    EXPECT_EQ(w.regenerations, again.regenerations);
    ASSERT_EQ(w.layout.obstacles.size(), again.layout.obstacles.size());
    EXPECT_EQ(w.layout.obstacles[0].p_WO, again.layout.obstacles[0].p_WO);
    EXPECT_TRUE(check_solvable(w.layout, kBody).solvable);
    regenerated += w.regenerations;
  }
  EXPECT_GT(regenerated, 0);
}

TEST(GeneratedWorlds, ALevelNoWorldCanSolveIsAnErrorNamingIt) {
  CurriculumParams p;
  p.scale_min = p.scale_max = 40.0;  // every obstacle fills the enclosure
  SolvabilityParams check;
  check.resolution_m = 0.2;
  std::mt19937_64 rng(0);
  try {
    generate_solvable_level(4, rng, p, kBody, check, 5);
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("level 4"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace navrl::sim
