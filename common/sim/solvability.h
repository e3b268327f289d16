#pragma once
// Can a world be solved? A 3-D search for the drone's collision body from spawn to goal over
// the conservative occupancy grid of sim/occupancy.h: A* over the 26-neighbourhood, then the
// path shortened by lines of sight through free cells (both keep the grid's proof that the
// body, at any yaw, touches nothing). Also: whether the straight spawn-goal line is blocked
// in 3-D, and the curriculum generator that only hands out solvable worlds.
//
// What "solvable" means and does not mean: the verdict is for the body's geometry (ODE
// contact) and the enclosure bounds; the depth-based collision margin (sim/task.h) only looks
// ahead through the camera and is not part of it. A world the search calls unsolvable may
// still have a passage narrower than the inflated grid resolves (the check is conservative
// in that direction only); shortest_path_m is an upper bound on the shortest collision-free
// path of the body's centre through the inflated obstacles.

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "sim/collision_body.h"
#include "sim/layout.h"
#include "sim/occupancy.h"

namespace navrl::sim {

struct SolvabilityParams {
  double resolution_m = 0.1;  // grid cell size; <= 0.1 m for check-layout and the tests
  bool shorten = true;        // line-of-sight shortening of the A* path (its length only)
  bool straight_line = true;  // also test the straight line (straight_line_blocked)
};

struct SolvabilityReport {
  bool solvable = false;
  std::string reason;                   // why not, in words ("" when solvable)
  double shortest_path_m = -1;          // length of the path found (-1: none)
  bool straight_line_blocked = false;   // see straight_line_blocked()
  std::vector<Eigen::Vector3d> path_W;  // spawn, waypoints, goal (empty: none)
  std::size_t cells = 0, blocked_cells = 0, expanded_cells = 0;
  double grid_ms = 0, search_ms = 0;  // wall time of the two stages [ms]
};

// The full check of one layout (obstacles at its obstacle_height).
SolvabilityReport check_solvable(const WorldLayout& layout, const CollisionBody& body,
                                 const SolvabilityParams& params = {});

// True if a drone flying the straight line from spawn to goal, nose along the line, would
// touch an obstacle: some obstacle point lies within the cylinder of the body's inradius
// (half its smaller horizontal side) and half height around a point of the segment. That
// cylinder swept along the line lies inside the swept box, so "blocked" is certain.
bool straight_line_blocked(const WorldLayout& layout, const TriangleMesh& obstacles_W,
                           const CollisionBody& body);

// The check every generated world must pass (cheap enough for each env reset): the 2-D
// column search (column_path_exists, sim/occupancy.h) or, failing that, check_solvable without
// shortening or the straight-line test, both at check.resolution_m. True is a proof; false
// may also reject a world only a finer grid would prove solvable.
bool quick_solvable(const WorldLayout& layout, const CollisionBody& body,
                    const SolvabilityParams& check);

// Curriculum worlds that pass quick_solvable: draws generate_level(level, rng, params) until
// one does; `regenerations` is how many were drawn and thrown away. Deterministic in rng. Throws
// std::runtime_error naming the level after max_attempts unsolvable draws (a configuration no world
// of the level can satisfy).
struct GeneratedWorld {
  WorldLayout layout;
  int regenerations = 0;
};
GeneratedWorld generate_solvable_level(int level, std::mt19937_64& rng,
                                       const CurriculumParams& params, const CollisionBody& body,
                                       const SolvabilityParams& check, int max_attempts = 1000);

}  // namespace navrl::sim
